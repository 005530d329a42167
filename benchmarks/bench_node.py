# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node on a shared robot computer (issue 13) and under load (issue 8): CPU per IMU
sample against bare rclpy echo nodes, with the aiding on against off (issue 31), the highest
lossless rate with service clients while another process keeps one core busy (with gravity_mag
too), FrameListener lookups, a 60 s load run and faults. Every process is separate, DDS on
loopback. ``python benchmarks/bench_node.py --short`` is a quick check that it runs (its
figures are not the table's)."""
import os
import random
import subprocess
import sys
import time

from common import Table
from support.env import SUPPORT

RATED_HZ = 400
STEPS = (100, 200, 300, 400, 600, 800, 1000, 1250, 1500, 2000, 2500, 3000)
#: seconds of each CPU run and of each lossless step, and the CPU runs per case (--short lowers them)
RUN = {'cpu_s': 10.0, 'cpu_runs': 2, 'step_s': 2.0}


def cpu_s(pid):
    """User + system CPU seconds of a process so far."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class Proc:
    """A node process started from a command; ``wait_line(text)`` waits on its output."""

    def __init__(self, cmd, env=None):
        self.p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  env=dict(os.environ, **(env or {})))

    def wait_line(self, text, timeout=60.0):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            line = self.p.stdout.readline()
            if not line:
                return False
            if text in line:
                return True
        return False

    def stop(self):
        if self.p.poll() is None:
            self.p.terminate()
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait(timeout=5)


def node_cmd(*ros_args):
    from support.rosproc import node_executable
    return [node_executable(), '--ros-args', *ros_args]


def echo_cmd(raw=False):
    return [sys.executable, str(SUPPORT / 'echo_node.py')] + (['--raw'] if raw else [])


def cpu_per_sample(cmd, up, rate=RATED_HZ, seconds=None, mag_every=0, env=None):
    """CPU seconds of the node's process per IMU sample over a paced stream (us); ``mag_every``:
    a MagneticField with every that many IMU samples (0: none)."""
    seconds = seconds or RUN['cpu_s']
    node = Proc(cmd, env=env)
    try:
        assert node.wait_line(up), f'{cmd} did not come up'
        pub = subprocess.Popen([sys.executable, str(SUPPORT / 'imu_publisher.py'), str(rate), str(seconds),
                                str(1_750_000_000_000_000_000), str(mag_every)], stdout=subprocess.PIPE, text=True)
        assert pub.stdout.readline().startswith('imu_publisher matched')
        c0 = cpu_s(node.p.pid)
        pub.wait(timeout=seconds + 60)
        time.sleep(0.2)                                  # the last samples are handled
        c1 = cpu_s(node.p.pid)
        return (c1 - c0) / (rate * seconds) * 1e6
    finally:
        node.stop()


def cpu_table():
    t = Table('attitude_node CPU per IMU sample (issue 13)',
              f"{RATED_HZ} Hz for 10 s from an IMU driver process; the figure is the node process's user + system "
              'CPU per sample (best of 2 runs), the peers are bare rclpy echo nodes (Imu in, PoseStamped out, no '
              'maths): '
              'the plain one (message classes, executor callback) and one with raw=True and a pre-serialized output. '
              'With the aiding on (issue 31) the node runs its compiled per-sample step (docs/kernels.md); gravity_mag '
              'gets a MagneticField with every IMU sample from the same driver process; the Python step '
              '(FRAMES_KIN_PURE_PYTHON=1) is the figure before issue 31. '
              'Targets: <= 1.0x the plain echo node; correction gravity <= 1.15x and gravity_mag <= 1.25x correction '
              'none, in the same run.')
    runs = {}
    pure = {'FRAMES_KIN_PURE_PYTHON': '1'}
    cases = [('echo', echo_cmd(), 'echo_node up', 0, None), ('echo_raw', echo_cmd(True), 'echo_node up', 0, None),
             ('node', node_cmd(), 'attitude_node up', 0, None),
             ('node_dec10', node_cmd('-p', 'output_decimation:=10'), 'attitude_node up', 0, None),
             ('node_gravity', node_cmd('-p', 'correction:=gravity'), 'attitude_node up', 0, None),
             ('node_gravity_mag', node_cmd('-p', 'correction:=gravity_mag'), 'attitude_node up', 1, None),
             ('node_gravity_py', node_cmd('-p', 'correction:=gravity'), 'attitude_node up', 0, pure),
             ('node_gravity_mag_py', node_cmd('-p', 'correction:=gravity_mag'), 'attitude_node up', 1, pure),
             ('node_tf', node_cmd('-p', 'publish_tf:=true'), 'attitude_node up', 0, None)]
    for _ in range(RUN['cpu_runs']):
        for name, cmd, up, mag_every, env in cases:
            runs.setdefault(name, []).append(cpu_per_sample(cmd, up, mag_every=mag_every, env=env))
    best = {k: min(v) for k, v in runs.items()}
    e, er = best['echo'], best['echo_raw']
    t.add('attitude_node, every output', f'{best["node"]:.0f} us', f'echo {e:.0f} us', f'{best["node"] / e:.2f}x',
          '<= 1.0x', best['node'] <= e)
    t.add('attitude_node vs the raw echo node', f'{best["node"]:.0f} us', f'echo raw {er:.0f} us',
          f'{best["node"] / er:.2f}x', '-', None)
    n, g, gm = best['node'], best['node_gravity'], best['node_gravity_mag']
    t.add('attitude_node, correction gravity (issues 15, 31)', f'{g:.0f} us', f'correction none {n:.0f} us',
          f'{g / n:.2f}x', '<= 1.15x', g <= 1.15 * n)
    t.add('attitude_node, correction gravity_mag, a field with every sample (issue 31)', f'{gm:.0f} us',
          f'correction none {n:.0f} us', f'{gm / n:.2f}x', '<= 1.25x', gm <= 1.25 * n)
    for kind, k in (('gravity', 'node_gravity'), ('gravity_mag, a field with every sample', 'node_gravity_mag')):
        t.add(f'attitude_node, correction {kind}: the compiled step against the Python step (issue 31)',
              f'{best[k]:.0f} us', f'Python step {best[k + "_py"]:.0f} us',
              f'-{best[k + "_py"] - best[k]:.0f} us per sample', '-', None)
    t.add('attitude_node, publish_tf (issue 16)', f'{best["node_tf"]:.0f} us',
          f'publish_tf false {best["node"]:.0f} us',
          f'+{best["node_tf"] - best["node"]:.0f} us per sample', '-', None)
    t.add('attitude_node, output_decimation 10', f'{best["node_dec10"]:.0f} us', f'echo {e:.0f} us',
          f'{best["node_dec10"] / e:.2f}x', '-', None)
    return t


def lossless(kind, rates=None, seconds=None):
    """(highest lossless rate, {rate: (received, sent)}) with 3 service clients calling, while
    a busy-loop process keeps one core busy. ``kind``: 'echo', 'node' or 'node_gravity_mag' (fields
    at 100 Hz with the IMU stream; every IMU sample's output must come back)."""
    seconds, rates = seconds or RUN['step_s'], rates or STEPS
    mag_hz = 100.0 if kind == 'node_gravity_mag' else 0.0
    import rclpy  # noqa: F401

    from support.loadgen import Driver, HammerProcess
    busy = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    bare = node = ham = None
    try:
        if kind == 'echo':
            node = Proc(echo_cmd())
            assert node.wait_line('echo_node up')
            bare = Proc([sys.executable, str(SUPPORT / 'trigger_server.py')])
            assert bare.wait_line('trigger_server up')
            ham = HammerProcess(3, trigger=True)
        else:
            aid = ('-p', 'correction:=gravity_mag') if mag_hz else ()
            node = Proc(node_cmd('-p', 'diagnostics_period:=0.5', *aid))
            assert node.wait_line('attitude_node up')
            ham = None
        d = Driver(f'bench_lossless_{kind}')
        assert d.wait_matched(node_reports=kind != 'echo'), f'{kind} did not come up'
        t0 = 1_800_000_000_000_000_000
        d.collect(d.stream(200, 0.5, t0, mag_hz=mag_hz))
        if ham is None:
            ham = HammerProcess(3)
        ham.start()
        assert ham.wait_answers(3)
        best, seen = 0, {}
        for k, r in enumerate(rates):
            sent = d.stream(r, seconds, t0 + (k + 1) * 10_000_000_000, mag_hz=mag_hz)
            n, _ = d.collect(sent, timeout=5)
            seen[r] = (n, len(sent))
            if n != len(sent):
                break
            best = r
        ham.stop()
        d.close()
        return best, seen
    finally:
        if ham is not None:
            ham.close()
        busy.terminate()
        busy.wait(timeout=5)
        for p in (node, bare):
            if p is not None:
                p.stop()


def lossless_table():
    t = Table('Highest lossless IMU rate on a shared computer (issue 13)',
              'Steps of ' + ', '.join(map(str, STEPS)) + ' Hz, 2 s each, with 3 service clients calling in a loop '
              '(transform_vector on attitude_node; a bare std_srvs/Trigger server beside the echo node) while a '
              'busy-loop process keeps one of the 2 cores busy. With correction gravity_mag (issue 31) the driver also '
              'sends a MagneticField at 100 Hz, and a step counts as lossless when the output of every IMU sample '
              'came back. Targets: >= 400 Hz and >= 0.9x the echo node under the same conditions; gravity_mag '
              '>= 2000 Hz.')
    eb, es = lossless('echo')
    nb, ns = lossless('node')
    gb, gs = lossless('node_gravity_mag')
    t.add('highest lossless rate, one core busy, 3 service clients', f'{nb} Hz', f'echo {eb} Hz',
          f'{nb / eb:.2f}x' if eb else '-', '>= 400 Hz and >= 0.9x', nb >= 400 and (not eb or nb / eb >= 0.9))
    t.add('highest lossless rate, correction gravity_mag, fields at 100 Hz, one core busy, 3 service clients '
          '(issue 31)', f'{gb} Hz', f'correction none {nb} Hz', f'{gb / nb:.2f}x' if nb else '-', '>= 2000 Hz',
          gb >= 2000)
    for kind, seen in (('attitude_node', ns), ('attitude_node gravity_mag', gs), ('echo node', es)):
        first = [r for r in seen if seen[r][0] != seen[r][1]]
        if first:
            r = first[0]
            t.add(f'{kind} at {r} Hz (the first step with loss): delivered', f'{seen[r][0]} / {seen[r][1]}', '-', '-',
                  '-', None)
    return t


def listener_table():
    """FrameListener lookup cost against the service and its agreement with it."""
    import timeit

    from frames_kin.ros.client import FrameClient, FrameListener
    from support.loadgen import Driver
    t = Table('FrameListener: local lookups (issue 13)',
              'A FrameListener in a client process follows attitude_node (200 Hz IMU from a driver in the same '
              'process); lookups imu_link -> enu at the latest sample. The peer is one FrameClient call of the '
              'service for the same query. Target: a lookup <= 5 us; answers equal to the service to 1e-12.')
    import rclpy
    node_p = Proc(node_cmd())
    try:
        assert node_p.wait_line('attitude_node up')
        n = rclpy.create_node('bench_listener')
        d = Driver('bench_listener_driver')
        assert d.wait_matched()
        fl = FrameListener(n)
        fc = FrameClient(n)
        assert fc.wait_for_service(10)
        d.collect(d.stream(200, 1.0, 1_850_000_000_000_000_000))
        assert fl.wait(10)
        v, p = (0.3, -1.2, 2.0), (1.0, 0.5, -0.25)
        worst = 0.0
        for _ in range(200):
            for a, b in ((fl.transform_point, fc.transform_point), (fl.transform_vector, fc.transform_vector)):
                got, want = a('imu_link', 'enu', v), b('imu_link', 'enu', v)
                worst = max(worst, max(abs(x - y) for x, y in zip(got, want)))
            got = fl.transform_velocity('imu_link', 'enu', v, p)
            want = fc.transform_velocity('imu_link', 'enu', v, p)
            worst = max(worst, max(abs(x - y) for x, y in zip(got, want)))
        per = {}
        nn = 20000
        per['vector'] = timeit.timeit(lambda: fl.transform_vector('imu_link', 'enu', v), number=nn) / nn
        per['point'] = timeit.timeit(lambda: fl.transform_point('imu_link', 'enu', v), number=nn) / nn
        per['velocity'] = timeit.timeit(lambda: fl.transform_velocity('imu_link', 'enu', v, p), number=nn) / nn
        per['lookup'] = timeit.timeit(lambda: fl.lookup('enu', 'imu_link'), number=nn) / nn
        svc = timeit.timeit(lambda: fc.transform_vector('imu_link', 'enu', v), number=300) / 300
        for k, s in per.items():
            query = k != 'lookup'           # the point, vector and velocity queries; lookup() is extra
            t.add(f'FrameListener {k} (latest)' if query else 'FrameListener.lookup() (the whole Motion, latest)',
                  f'{s * 1e6:.2f} us', f'FrameClient call {svc * 1e3:.3f} ms', f'{svc / s:.0f}x faster',
                  '<= 5 us' if query else '-', s <= 5e-6 if query else None)
        t.add('largest difference FrameListener - service (600 queries)', f'{worst:.2e}', '-', '-', '<= 1e-12',
              worst <= 1e-12)
        fl.destroy()
        fc.destroy()
        d.close()
        n.destroy_node()
    finally:
        node_p.stop()
    return t


def soak_table():
    from support.loadgen import Driver, HammerProcess, rss_mb
    from support.rosproc import NodeProcess
    soak = Table('Load run (issue 8)', f'IMU at the rated {RATED_HZ} Hz for 60 s from a driver process, plus 3 '
                 'transform_vector clients (call_async + spin_until_future_complete, each on its own thread, what '
                 'rclpy leaves on the executor run between calls) in '
                 "another process; received is the node's own count, outputs are the poses the driver got "
                 "back; memory is the node's resident set.")
    proc = NodeProcess('-p', 'diagnostics_period:=0.5')
    ham = HammerProcess(3)
    try:
        d = Driver('bench_soak')
        assert d.wait_matched()
        t0 = 1_900_000_000_000_000_000
        d.collect(d.stream(RATED_HZ, 0.5, t0))
        c0 = int(d.node_counts().get('received', -1))
        ham.start()
        assert ham.wait_answers(3)
        m0 = rss_mb(proc.proc.pid)
        sent = d.stream(RATED_HZ, 60.0, t0 + 1_000_000_000)
        n, _ = d.collect(sent)
        received = int(d.node_counts().get('received', -1)) - c0
        m1 = rss_mb(proc.proc.pid)
        p50 = ham.stop()
        d.close()
    finally:
        ham.close()
        _, rc, out, err = proc.stop()
    soak.add('IMU samples received by the node', f'{received} / {len(sent)}', '-', '-', 'no loss',
             received == len(sent))
    soak.add('outputs back at the driver', f'{n} / {len(sent)}', '-', '-', 'no loss', n == len(sent))
    soak.add('service calls answered', f'{ham.answers} / {ham.calls}', '-', f'p50 {p50:.2f} ms', 'all',
             ham.answers == ham.calls)
    soak.add('memory growth over 60 s', f'{m1 - m0:.2f} MB', '-', '-', '< 10 MB', m1 - m0 < 10)
    soak.add('error lines in the node log', str(err.count('[ERROR]')), '-', '-', '0', err.count('[ERROR]') == 0)
    return soak


def short():
    """A quick check that the CPU and lossless tables run (2 s runs, one of each, three lossless
    steps): the figures of a noisy or short run are not the table's (bash scripts/bench.sh node)."""
    global STEPS
    RUN.update(cpu_s=2.0, cpu_runs=1, step_s=0.5)
    STEPS = (400, 1000, 2000)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    rclpy.init()
    try:
        return [cpu_table(), lossless_table()]
    finally:
        rclpy.try_shutdown()


def run():
    """Return the tables."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(10, 99)))
    import rclpy
    rclpy.init()
    try:
        tables = [cpu_table(), lossless_table(), listener_table()]
        import bench_services
        tables.append(bench_services.table())
        tables.append(bench_services.slowdown())
        tables.append(soak_table())
        return tables
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    for tb in (short() if '--short' in sys.argv else run()):
        print(tb.markdown())
