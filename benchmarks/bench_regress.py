# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 17: frames-kin-regress throughput: cases per second with 1 and 2 local workers and on a
Dask cluster of 2 workers (scheduler and workers as processes on loopback), and the fixed cost
per case."""
import pathlib
import tempfile

from common import per_run, Table


def _suite(folder, n, duration, rate):
    from frames_kin.tools.simulate import main as simulate
    (folder / 'bags').mkdir(parents=True)
    lines = ['defaults: {tolerance_deg: 1.0e-9}', 'references: refs', 'cases:']
    for k in range(n):
        simulate(['coning', '-o', str(folder / 'bags' / f'b{k}'), '--duration', str(duration), '--rate', str(rate),
                  '--gyro-noise', '1e-3', '--seed', str(k)])
        lines.append(f'  - {{name: c{k}, bag: bags/b{k}}}')
    (folder / 'suite.yaml').write_text('\n'.join(lines) + '\n')
    return folder / 'suite.yaml'


def run():
    """Return the table."""
    from frames_kin.tools.regress import main as regress
    from support.dask_cluster import Cluster
    tmp = pathlib.Path(tempfile.mkdtemp())
    n = 20
    suite = _suite(tmp / 'big', n, 60, 400)                  # 24 000 samples per case
    tiny = _suite(tmp / 'tiny', n, 0.05, 100)                # 6 samples per case: the fixed cost
    for s in (suite, tiny):
        regress([str(s), '--record-references', str(s.parent / 'refs'), '--quiet'])
    one = per_run(lambda: regress([str(suite), '--workers', '1', '--quiet']), repeat=3)
    two = per_run(lambda: regress([str(suite), '--workers', '2', '--quiet']), repeat=3)
    fixed = per_run(lambda: regress([str(tiny), '--workers', '1', '--quiet']), repeat=3)
    cl = Cluster(tmp)
    try:
        dask2 = per_run(lambda: regress([str(suite), '--scheduler', cl.address, '--quiet']), repeat=3)
    finally:
        cl.close()
    t = Table('Regression suites (issue 17)',
              f'A suite of {n} simulated bags (coning, 400 Hz, 60 s: 24 000 IMU messages each) compared with their '
              'references; wall time of the whole `frames-kin-regress` run, best of 3. The fixed cost is the same '
              f'run over {n} bags of 6 messages, per case. Dask: `dask scheduler` and 2 `dask worker` processes '
              '(1 thread each) on loopback, started once.')
    t.add('2 local workers vs 1', f'{n / two[0]:.2f} cases/s', f'1 worker {n / one[0]:.2f} cases/s',
          f'{one[0] / two[0]:.2f}x', '>= 1.7x', one[0] / two[0] >= 1.7)
    t.add('Dask, 2 workers vs the local pool of 2', f'{n / dask2[0]:.2f} cases/s', f'local {n / two[0]:.2f} cases/s',
          f'{dask2[0] / two[0]:.2f}x time', '<= 1.10x', dask2[0] <= 1.10 * two[0])
    t.add('fixed cost per case (1 worker)', f'{fixed[0] / n * 1e3:.0f} ms', '-', '-', '<= 200 ms',
          fixed[0] / n <= 0.2)
    return [t]
