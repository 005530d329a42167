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
import threading
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from frames_kin.tools.regress import main as regress
from frames_kin.tools.replay import main as replay
from frames_kin.tools.simulate import main as simulate
from support.dask_cluster import Cluster
from support.env import REPO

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


def _files(folder):
    """{relative path: bytes} of every file under ``folder``."""
    return {str(f.relative_to(folder)): f.read_bytes() for f in sorted(folder.rglob('*')) if f.is_file()}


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
    for k in range(8):                               # the reference cases too, not only the truth case
        assert f'<img src="case{k}.png"' in index and (rep / f'case{k}.png').stat().st_size > 10_000
    # a case's plot is its own data: the bytes of that case's replay alone with --plot
    alone = tmp_path / 'alone.png'
    assert replay([str(suite_dir / 'bags' / 'b3'), '--compare', str(suite_dir / 'refs' / 'case3'), '--plot',
                   str(alone), '--quiet']) == 0
    assert alone.read_bytes() == (rep / 'case3.png').read_bytes() != (rep / 'case4.png').read_bytes()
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
    # re-recording says what changed and by how much; nothing changed is 0, as the bytes say
    refs = tmp_path / 'refs'
    assert regress([str(good), '--record-references', str(refs), '--quiet']) == 0
    first = _files(refs)
    capsys.readouterr()
    assert regress([str(good), '--record-references', str(refs), '--quiet']) == 0
    out = capsys.readouterr().out
    assert _files(refs) == first and len(first) == 16
    assert out.count('RECORDED') == 8 and out.count(': unchanged') == 8, out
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
    # a near miss names the key meant, as the params file's warning does; a far one names none
    for text, msg in (('cases:\n  - {name: a, bag: x, tolerence_deg: 1}\n', "(did you mean 'tolerance_deg'?)"),
                      ('cases:\n  - {name: a, bag: x, init-from-truth: true}\n', "(did you mean 'init_from_truth'?)"),
                      ('defaults: {timeout: 5}\ncases:\n  - {name: a, bag: x}\n', "(did you mean 'timeout_s'?)"),
                      ('reference: r\ncases:\n  - {name: a, bag: x}\n', "unknown top-level key 'reference' (did "
                       "you mean 'references'?)"),
                      ('cases:\n  - {name: a, bag: x, qqqq: 1}\n', "unknown key 'qqqq' (frames-kin-replay")):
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
            'from frames_kin.tools.regress import case\n'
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

    from frames_kin.tools.regress import dask_runner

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


# --- figures, references, plots and case processes against independent references -----------------

def _poses(bag):
    """Stamps (ns) and x, y, z, w of /attitude/pose through rosbags' own deserializer."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    t, q = [], []
    with AnyReader([pathlib.Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for con, _, raw in r.messages([c for c in r.connections if c.topic == '/attitude/pose']):
            m = r.deserialize(raw, con.msgtype)
            o = m.pose.orientation
            t.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            q.append((o.x, o.y, o.z, o.w))
    return np.array(t), np.array(q)


def test_identical_orientations_compare_as_exactly_zero_and_others_as_scipy():
    from scipy.spatial.transform import Rotation

    from frames_kin.tools.compare import errors_deg
    rng = np.random.default_rng(7)
    r = Rotation.random(5000, random_state=7)
    q = r.as_quat()[:, [3, 0, 1, 2]] * (1.0 + 1e-10 * rng.standard_normal((5000, 1)))    # unit to 1e-10
    assert not errors_deg(q, q).any() and not errors_deg(q, -q).any()
    d = Rotation.from_rotvec(rng.standard_normal((5000, 3)) * np.logspace(-9, 0.4, 5000)[:, None])
    q2 = (r * d).as_quat()[:, [3, 0, 1, 2]] * rng.choice([-1.0, 1.0], (5000, 1))
    np.testing.assert_allclose(errors_deg(q, q2), np.degrees(d.magnitude()), rtol=0, atol=1e-11)


def test_references_of_a_truth_case_are_its_own_output_and_it_still_compares_with_its_truth(tmp_path, capsys):
    data = REPO / 'test' / 'data'
    truth = ['--truth-topic', '/ground_truth/pose', '--truth-frame', 'ned', '--init-from-truth', '--bias-from-rest',
             '0.9']
    (tmp_path / 's.yaml').write_text(
        f'references: refs\ncases:\n  - {{name: plain, bag: {data}/coning_100hz, tolerance_deg: 1.0e-9}}\n'
        f'  - {{name: truth, bag: {data}/tumbling_noisy, truth_topic: /ground_truth/pose, truth_frame: ned,\n'
        '     init_from_truth: true, bias_from_rest: 0.9, at: [1], tolerance_deg: 0.1, estimate_time_offset: true}\n')
    assert regress([str(tmp_path / 's.yaml'), '--record-references', str(tmp_path / 'refs'), '--quiet']) == 0
    out = capsys.readouterr().out
    assert 'RECORDED truth: new' in out and 'RECORDED plain: new' in out, out
    # the recorded bag is what the case's options write, the start from the truth included
    assert replay([str(data / 'tumbling_noisy'), *truth, '-o', str(tmp_path / 'alone'), '--quiet']) == 0
    assert _files(tmp_path / 'refs' / 'truth') == _files(tmp_path / 'alone')
    js = tmp_path / 'r.json'
    assert regress([str(tmp_path / 's.yaml'), '--json', str(js), '--quiet']) == 0
    res = {c['name']: c for c in json.loads(js.read_text())['cases']}
    assert 'within 0.1 deg' in res['truth']['message'] and res['plain']['figures']['max_deg'] == 0.0
    capsys.readouterr()


def test_figures_in_the_json_and_junit_are_numpys_on_the_cases_errors(suite_dir, tmp_path, capsys):
    # against another integrator's output the errors grow through the run: RMS, mean and max differ
    (tmp_path / 'euler.yaml').write_text('/**:\n  ros__parameters:\n    integrator: euler\n')
    bag, ref, out = suite_dir / 'bags' / 'b3', tmp_path / 'ref', tmp_path / 'out'
    assert replay([str(bag), '--params', str(tmp_path / 'euler.yaml'), '-o', str(ref), '--quiet']) == 0
    (tmp_path / 's.yaml').write_text(f'cases:\n  - {{name: m, bag: {bag}, reference: {ref}, output: {out}, '
                                     'at: [0.5, 2], tolerance_deg: 90}\n')
    js, junit = tmp_path / 'r.json', tmp_path / 'r.xml'
    assert regress([str(tmp_path / 's.yaml'), '--json', str(js), '--junit', str(junit), '--quiet']) == 0
    from scipy.spatial.transform import Rotation
    ta, qa = _poses(out)
    tb, qb = _poses(ref)
    common, ia, ib = np.intersect1d(ta, tb, return_indices=True)
    err = np.degrees((Rotation.from_quat(qa[ia]).inv() * Rotation.from_quat(qb[ib])).magnitude())
    t = (common - common[0]) * 1e-9
    rms = np.sqrt(np.mean(err ** 2))
    assert rms > 1.05 * err.mean() and err.max() > 1.05 * rms
    want = {'max_deg': err.max(), 'rms_deg': rms, 'samples': len(err),
            'error_at_0.5s_deg': err[np.argmin(np.abs(t - 0.5))], 'error_at_2s_deg': err[np.argmin(np.abs(t - 2))]}
    f = json.loads(js.read_text())['cases'][0]['figures']
    got = {'max_deg': f['max_deg'], 'rms_deg': f['rms_deg'], 'samples': f['samples'],
           'error_at_0.5s_deg': f['at']['0.5'], 'error_at_2s_deg': f['at']['2']}
    props = {p.get('name'): float(p.get('value')) for p in _cases(junit.read_text())[0]['m'].find('properties')}
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=1e-9) and props[k] == pytest.approx(v, rel=1e-9), (k, got, props)
    capsys.readouterr()


def test_a_dead_case_process_is_replaced(tmp_path):
    from frames_kin.tools.regress import case
    data = REPO / 'test' / 'data'
    ok = {'name': 'ok', 'argv': [str(data / 'coning_100hz'), '--compare', str(data / 'coning_100hz_ref'),
                                 '--truth-topic', '/ground_truth/pose', '--init-from-truth', '--tolerance-deg', '1e-9',
                                 '--quiet'], 'timeout_s': 60.0}
    assert case.run_guarded(ok)['status'] == 'passed'
    w = case._LOCAL.worker
    # killed between cases (an OOM killer, say): the next case gets a new process
    os.kill(w.proc.pid, signal.SIGKILL)
    w.proc.join(10)
    res = case.run_guarded(ok)
    assert res['status'] == 'passed', res
    # killed during a case (its bag a FIFO that never delivers): that case is the error, the next passes
    os.mkfifo(tmp_path / 'hang.mcap')
    w = case._LOCAL.worker
    killer = threading.Timer(1.0, os.kill, (w.proc.pid, signal.SIGKILL))
    killer.start()
    res = case.run_guarded({'name': 'hang', 'argv': [str(tmp_path / 'hang.mcap'), '--truth-topic',
                                                     '/ground_truth/pose', '--quiet'], 'timeout_s': 60.0})
    killer.join()
    assert res['status'] == 'error' and res['message'] == 'the case process died (exit code -9)', res
    res = case.run_guarded(ok)
    assert res['status'] == 'passed' and case._LOCAL.worker.proc.pid != w.proc.pid, res
    case._LOCAL.worker.stop()
