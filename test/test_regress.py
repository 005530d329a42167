# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-regress: suites of replay cases, JUnit/JSON/report outputs, references, and the
same suite on a real Dask cluster (scheduler and workers as separate processes, loopback)."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import pytest

from frames_kin.tools.regress import main as regress
from frames_kin.tools.simulate import main as simulate

SCENARIOS = ('constant_rate', 'fixed_axis', 'coning', 'tumbling', 'manoeuvre')


@pytest.fixture(scope='module')
def suite_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp('suite')
    (d / 'bags').mkdir()
    for k in range(8):
        sc = SCENARIOS[k % len(SCENARIOS)]
        assert simulate([sc, '-o', str(d / 'bags' / f'b{k}'), '--duration', '3', '--rate', str(100 + 50 * k),
                         '--gyro-noise', '1e-3', '--seed', str(k)]) == 0
    # a corrupt bag: the MCAP file cut in half
    src = next((d / 'bags' / 'b0').glob('*.mcap'))
    (d / 'bags' / 'corrupt').mkdir()
    for f in (d / 'bags' / 'b0').iterdir():
        data = f.read_bytes()
        (d / 'bags' / 'corrupt' / f.name).write_bytes(data[:len(data) // 2] if f == src else data)
    (d / 'exp.yaml').write_text('/**:\n  ros__parameters:\n    integrator: exp\n')
    lines = ['defaults: {tolerance_deg: 1.0e-9}', 'references: refs', 'cases:']
    lines += [f'  - {{name: case{k}, bag: bags/b{k}}}' for k in range(8)]
    lines += ['  - {name: corrupt, bag: bags/corrupt}',
              # against the truth with the default method: outside a tolerance tighter than it achieves
              '  - {name: too_tight, bag: bags/b2, truth_topic: /ground_truth/pose, init_from_truth: true,'
              ' tolerance_deg: 1.0e-12, at: [1, 2]}']
    (d / 'suite.yaml').write_text('\n'.join(lines) + '\n')
    assert regress([str(d / 'suite.yaml'), '--record-references', str(d / 'refs'), '--quiet']) == 1   # corrupt
    return d


def _cases(xml_text):
    root = ET.fromstring(xml_text)
    suites = root.findall('testsuite')
    assert root.tag == 'testsuites' and len(suites) == 1
    return {tc.get('name'): tc for tc in suites[0].findall('testcase')}, suites[0]


def test_suite_junit_json_and_report(suite_dir, tmp_path, capsys):
    junit, js, rep = tmp_path / 'r.xml', tmp_path / 'r.json', tmp_path / 'report'
    rc = regress([str(suite_dir / 'suite.yaml'), '--junit', str(junit), '--json', str(js), '--report', str(rep),
                  '--workers', '2', '--quiet'])
    assert rc == 1
    cases, ts = _cases(junit.read_text())
    assert len(cases) == 10 and ts.get('tests') == '10' and ts.get('failures') == '1' and ts.get('errors') == '1'
    assert set(cases) == {f'case{k}' for k in range(8)} | {'corrupt', 'too_tight'}
    err = cases['corrupt'].find('error')
    assert err is not None and 'cannot read bag' in err.get('message') and 'magic is invalid' in (err.text or '')
    fail = cases['too_tight'].find('failure')
    props = {p.get('name'): float(p.get('value')) for p in cases['too_tight'].find('properties')}
    assert fail is not None and 'outside the tolerance 1e-12 deg' in fail.get('message')
    assert props['max_deg'] > 1e-12 and f'{props["max_deg"]:.6g}' in fail.get('message')
    assert set(props) >= {'max_deg', 'rms_deg', 'samples', 'error_at_1s_deg', 'error_at_2s_deg'}
    for k in range(8):
        tc = cases[f'case{k}']
        assert tc.find('failure') is None and tc.find('error') is None
        assert float({p.get('name'): p.get('value') for p in tc.find('properties')}['max_deg']) <= 1e-9
    data = json.loads(js.read_text())
    assert [c['status'] for c in data['cases']].count('passed') == 8
    # the report: a plot per comparing case and an index that names each
    index = (rep / 'index.html').read_text()
    assert all(f'case{k}' in index for k in range(8)) and (rep / 'too_tight.png').stat().st_size > 10_000
    assert not list(tmp_path.glob('.report-*')) and not list(tmp_path.glob('.r.*'))
    capsys.readouterr()


def test_references_rerun_passes_and_a_parameter_change_fails_the_changed_cases(suite_dir, tmp_path, capsys):
    # the suite with its references only (no bad cases): all pass
    good = tmp_path / 'good.yaml'
    good.write_text('\n'.join(ln for ln in (suite_dir / 'suite.yaml').read_text().splitlines()
                              if 'corrupt' not in ln and 'too_tight' not in ln and 'tolerance_deg: 1.0e-12' not in ln
                              and 'truth_topic' not in ln) .replace('references: refs', f'references: {suite_dir}/refs')
                    .replace('bag: bags', f'bag: {suite_dir}/bags') + '\n')
    assert regress([str(good), '--quiet']) == 0
    # a deliberate change of method: every case now differs from its reference, with figures
    changed = tmp_path / 'changed.yaml'
    exp = f'defaults: {{tolerance_deg: 1.0e-9, params: {suite_dir}/exp.yaml}}'
    changed.write_text(good.read_text().replace('defaults: {tolerance_deg: 1.0e-9}', exp))
    js = tmp_path / 'c.json'
    assert regress([str(changed), '--json', str(js), '--quiet']) == 1
    res = {c['name']: c for c in json.loads(js.read_text())['cases']}
    moving = [n for n, c in res.items() if c['status'] == 'failed']
    assert len(moving) >= 6, res                     # constant-rate cases are exact for exp too
    for n in moving:
        assert res[n]['figures']['max_deg'] > 1e-9 and 'outside the tolerance' in res[n]['message']
    # re-recording says what changed and by how much
    refs = tmp_path / 'refs'
    assert regress([str(changed).replace('changed', 'good'), '--record-references', str(refs), '--quiet']) == 0
    capsys.readouterr()
    assert regress([str(changed), '--record-references', str(refs), '--quiet']) == 0
    out = capsys.readouterr().out
    assert out.count('RECORDED') == 8 and 'changed: max' in out


def test_suite_file_errors_exit_2(tmp_path, capsys):
    bad = tmp_path / 's.yaml'
    for text, msg in (('cases:\n  - {name: a, bag: x, tolerence_deg: 1}\n', "case 'a': unknown key 'tolerence_deg'"),
                      ('defaults: {speed: 2}\ncases:\n  - {name: a, bag: x}\n', "defaults: unknown key 'speed'"),
                      ('cases:\n  - {name: a}\n', "case 'a' has no bag"),
                      ('cases:\n  - {name: a, bag: x}\n  - {name: a, bag: y}\n', "two cases are named 'a'"),
                      ('cases: []\n', 'non-empty list'), (':\n', 'not valid YAML')):
        bad.write_text(text)
        assert regress([str(bad)]) == 2
        assert msg in capsys.readouterr().err, text
    assert regress([str(tmp_path / 'none.yaml')]) == 2


def test_a_hanging_case_is_stopped_and_reported(tmp_path, capsys):
    # a bag that is a FIFO never delivers its data: the case hangs until its timeout
    os.mkfifo(tmp_path / 'hang.mcap')
    ok = tmp_path / 'ok'
    assert simulate(['constant_rate', '-o', str(ok), '--duration', '1']) == 0
    (tmp_path / 's.yaml').write_text('cases:\n  - {name: hang, bag: hang.mcap, truth_topic: /ground_truth/pose, '
                                     'timeout_s: 3}\n  - {name: fine, bag: ok, truth_topic: /ground_truth/pose}\n')
    js = tmp_path / 'r.json'
    t0 = time.monotonic()
    assert regress([str(tmp_path / 's.yaml'), '--json', str(js), '--quiet']) == 1
    assert time.monotonic() - t0 < 60
    res = {c['name']: c for c in json.loads(js.read_text())['cases']}
    assert res['hang']['status'] == 'error' and 'timed out after 3 s' in res['hang']['message']
    assert res['fine']['status'] == 'passed'
    capsys.readouterr()


class Cluster:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (no dashboards)."""

    def __init__(self, tmp):
        self.file = tmp / 'scheduler.json'
        dask = str(pathlib.Path(sys.executable).with_name('dask'))
        common = ['--no-dashboard']
        env = dict(os.environ)
        self.sched = subprocess.Popen([dask, 'scheduler', '--host', '127.0.0.1', '--port', '0', '--scheduler-file',
                                       str(self.file), *common], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                      env=env)
        t_end = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < t_end:
            time.sleep(0.1)
        assert self.file.exists(), 'the dask scheduler did not start'
        self.address = json.loads(self.file.read_text())['address']
        assert self.address.startswith('tcp://127.0.0.1:')
        self.workers = [subprocess.Popen([dask, 'worker', '--scheduler-file', str(self.file), '--host', '127.0.0.1',
                                          '--nworkers', '1', '--nthreads', '1', *common],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
                        for _ in range(2)]
        from distributed import Client
        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(2, timeout=60)

    def kill_a_busy_worker(self, timeout=60.0):
        """SIGKILL the first worker seen running a case; its address."""
        from distributed import Client
        with Client(self.address, timeout=30) as c:
            pids = c.run(os.getpid)
            t_end = time.monotonic() + timeout
            while time.monotonic() < t_end:
                busy = [a for a, tasks in c.processing().items() if tasks and a in pids]
                if busy:
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return busy[0]
                time.sleep(0.01)
        raise AssertionError('no worker was seen running a case')

    def close(self):
        for p in self.workers + [self.sched]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.workers + [self.sched]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


def test_the_same_suite_on_a_dask_cluster_gives_the_same_json_even_when_a_worker_dies(suite_dir, tmp_path, capsys):
    pytest.importorskip('distributed', reason='dask.distributed is in requirements.txt')
    local = tmp_path / 'local.json'
    assert regress([str(suite_dir / 'suite.yaml'), '--json', str(local), '--quiet']) == 1
    cl = Cluster(tmp_path)
    try:
        remote = tmp_path / 'remote.json'
        assert regress([str(suite_dir / 'suite.yaml'), '--json', str(remote), '--scheduler', cl.address,
                        '--quiet']) == 1
        assert remote.read_text() == local.read_text()
        # a worker killed while the suite runs: its case runs again on the other worker
        killed = tmp_path / 'killed.json'
        proc = subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.regress', str(suite_dir / 'suite.yaml'),
                                 '--json', str(killed), '--scheduler', cl.address, '--quiet'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        cl.kill_a_busy_worker()
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 1, err
        assert killed.read_text() == local.read_text()
    finally:
        cl.close()
    capsys.readouterr()


def test_case_processes_start_with_the_allocators_default(tmp_path):
    # a Dask worker's MALLOC_TRIM_THRESHOLD_=65536 (its nanny's default) is not handed to the
    # case processes, and the worker's own environment keeps it
    code = ('import os, sys\n'
            'os.environ["MALLOC_TRIM_THRESHOLD_"] = "65536"\n'
            'from frames_kin.tools import case\n'
            'if __name__ == "__main__":\n'
            '    w = case._Worker()\n'
            '    env = open(f"/proc/{w.proc.pid}/environ", "rb").read().split(b"\\0")\n'
            '    inherited = any(e.startswith(b"MALLOC_TRIM_THRESHOLD_=") for e in env)\n'
            '    print(inherited, os.environ["MALLOC_TRIM_THRESHOLD_"])\n'
            '    w.stop()\n')
    script = tmp_path / 'probe.py'
    script.write_text(code)
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ['False', '65536'], r.stdout + r.stderr


def test_a_case_that_fails_on_every_worker_is_its_own_error(monkeypatch):
    # Dask hands back (type, exception, traceback) for a task that raised everywhere: the case
    # becomes an error naming the exception, and the other cases are still reported
    from distributed import LocalCluster

    from frames_kin.tools import dask_runner

    def task(case):
        if case['name'] == 'bad':
            raise ValueError('no such bag here')
        return {'name': case['name'], 'status': 'passed', 'figures': {}, 'message': 'done'}
    monkeypatch.setattr(dask_runner, '_task', task)
    # in one process (Dask's inproc transport: nothing listens on a port)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        out = dask_runner.run_on_cluster([{'name': 'good'}, {'name': 'bad'}], cl.scheduler_address)
    assert [r['status'] for r in out] == ['passed', 'error']
    assert out[1]['message'] == 'on the cluster: ValueError: no such bag here'
