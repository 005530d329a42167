# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 6 and 8: attitude_node against a bare rclpy echo node (separate processes, same
executor type), service round trips, and a load run (IMU at the rated rate plus service
clients) with memory growth."""
import os
import pathlib
import random
import subprocess
import sys
import time

from common import Table

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'test'))

RATES = (500, 750, 1000, 1250, 1500, 1750, 2000)
RATED_HZ = 400


def highest_lossless(d, seconds=2.0):
    from loadgen import percentile
    best, t0, lat_at = 0, 1_800_000_000_000_000_000, {}
    for rate in RATES:
        sent = d.stream(rate, seconds, t0)
        t0 += int((seconds + 1) * 1e9)
        n, lat = d.collect(sent, timeout=3)
        lat_at[rate] = (percentile(lat, 50), percentile(lat, 99), n, len(sent))
        if n == len(sent):
            best = rate
        else:
            break
    return best, lat_at


def service_p50(node, srv_type, name, make, n=300):
    import rclpy
    cli = node.create_client(srv_type, name)
    assert cli.wait_for_service(timeout_sec=20)
    lat = []
    for k in range(n):
        t = time.monotonic()
        fut = cli.call_async(make())
        rclpy.spin_until_future_complete(node, fut, timeout_sec=5)
        lat.append((time.monotonic() - t) * 1e3)
    node.destroy_client(cli)
    lat.sort()
    return lat[len(lat) // 2]


def faults(table):
    """Service fuzz and SIGTERM under load, as figures (test_soak.py asserts the same)."""
    import math
    import signal
    import threading

    import rclpy

    from frames_kin_interfaces.srv import TransformVector
    from loadgen import Driver, ServiceHammer
    from rosproc import NodeProcess
    rng = random.Random(11)
    names = ['ned', 'frd', 'enu', 'imu_link', '', 'x' * 5000, 'nö_ünïcode_帧', '/ned']
    vals = [0.0, 1.0, 1e308, math.nan, math.inf]
    proc = NodeProcess()
    node = rclpy.create_node('bench_fuzz')
    answered = refused = 0
    try:
        cli = node.create_client(TransformVector, 'transform_vector')
        assert cli.wait_for_service(timeout_sec=20)
        n = 2000
        for _ in range(n):
            r = TransformVector.Request(source_frame=rng.choice(names), target_frame=rng.choice(names),
                                        kind=rng.choice([0, 1, 2, 7]))
            r.vector.x, r.point.y = rng.choice(vals), rng.choice(vals)
            fut = cli.call_async(r)
            rclpy.spin_until_future_complete(node, fut, timeout_sec=5)
            if fut.result() is not None:
                answered += 1
                refused += not fut.result().success
        alive = proc.proc.poll() is None
    finally:
        node.destroy_node()
        proc.stop()
    table.add('service fuzz: random frames (empty, 5000 chars, unicode), kinds, NaN/inf/huge values',
              f'{answered} / {n} answered, {refused} refused with a message', '-', '-', 'no crash, all answered',
              alive and answered == n)
    proc = NodeProcess()
    d = Driver('bench_sigterm')
    assert d.wait_matched()
    ham = ServiceHammer(2)
    ham.start()
    th = threading.Thread(target=d.stream, args=(RATED_HZ, 3.0, 1_970_000_000_000_000_000), daemon=True)
    th.start()
    time.sleep(1.5)
    dt, rc, out, err = proc.stop(signal.SIGTERM)
    th.join(timeout=10)
    ham.stop()
    d.close()
    table.add('SIGTERM under load (IMU + service clients): exit time', f'{dt:.3f} s, exit code {rc}', '-', '-',
              '< 2 s, clean', dt < 2.0 and rc == 0 and 'Traceback' not in err)


def run():
    """Return the tables."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(10, 99)))
    import rclpy
    from std_srvs.srv import Trigger

    from frames_kin_interfaces.srv import TransformVector
    from loadgen import Driver, rss_mb, ServiceHammer
    from rosproc import NodeProcess
    rclpy.init()
    t = Table('attitude_node throughput and latency (issue 6)',
              "Separate processes on this 2-core machine, both nodes on SingleThreadedExecutor (rclpy's "
              'MultiThreadedExecutor dropped samples once a service client connected; EventsExecutor did not '
              'deliver cross-process here). Highest lossless rate from the steps ' + ', '.join(map(str, RATES))
              + ' Hz, 2 s each. Target: >= 0.9x the echo node.')
    results = {}
    try:
        for kind in ('echo', 'node'):
            proc = NodeProcess() if kind == 'node' else None
            echo = (None if kind == 'node' else
                    subprocess.Popen([sys.executable, str(HERE.parent / 'test' / 'echo_node.py')]))
            try:
                d = Driver(f'bench_{kind}')
                assert d.wait_matched(), f'{kind} did not come up'
                results[kind] = highest_lossless(d)
                d.close()
            finally:
                if proc:
                    proc.stop()
                if echo:
                    echo.terminate()
                    echo.wait(timeout=5)
        (eb, el), (nb, nl) = results['echo'], results['node']
        t.add('highest lossless IMU rate', f'{nb} Hz', f'echo {eb} Hz', f'{nb / eb:.2f}x' if eb else '-', '>= 0.9x',
              bool(eb) and nb / eb >= 0.9)
        for rate in (500, 1000):
            if rate in nl and rate in el:
                t.add(f'added latency at {rate} Hz, p50 / p99', f'{nl[rate][0]:.2f} / {nl[rate][1]:.2f} ms',
                      f'echo {el[rate][0]:.2f} / {el[rate][1]:.2f} ms', '-', '-', None)
        proc = NodeProcess()
        try:
            node = rclpy.create_node('bench_services')
            tv = service_p50(node, TransformVector, 'transform_vector',
                             lambda: TransformVector.Request(source_frame='imu_link', target_frame='enu', kind=1))
            tr = service_p50(node, Trigger, 'reset_attitude', Trigger.Request)
            t.add('transform_vector round trip p50 vs std_srvs/Trigger on the same node', f'{tv:.2f} ms',
                  f'Trigger {tr:.2f} ms', f'{tv / tr:.2f}x', '<= 1.2x', tv / tr <= 1.2)
            node.destroy_node()
        finally:
            proc.stop()
        soak = Table('Load run (issue 8)', f'IMU at the rated {RATED_HZ} Hz plus 3 transform_vector client '
                     "threads for 60 s; memory is the node's resident set.")
        proc = NodeProcess()
        try:
            d = Driver('bench_soak')
            assert d.wait_matched()
            t0 = 1_900_000_000_000_000_000
            d.collect(d.stream(RATED_HZ, 0.5, t0))
            ham = ServiceHammer(3)
            ham.start()
            time.sleep(2.0)
            m0 = rss_mb(proc.proc.pid)
            sent = d.stream(RATED_HZ, 60.0, t0 + 1_000_000_000)
            n, _ = d.collect(sent)
            m1 = rss_mb(proc.proc.pid)
            p50 = ham.stop()
            d.close()
        finally:
            _, rc, out, err = proc.stop()
        soak.add('IMU samples delivered', f'{n} / {len(sent)}', '-', '-', 'no loss', n == len(sent))
        soak.add('service calls answered', f'{ham.answers} / {ham.calls}', '-', f'p50 {p50:.2f} ms', 'all',
                 ham.answers == ham.calls)
        soak.add('memory growth over 60 s', f'{m1 - m0:.2f} MB', '-', '-', '< 10 MB', m1 - m0 < 10)
        soak.add('error lines in the node log', str(err.count('[ERROR]')), '-', '-', '0', err.count('[ERROR]') == 0)
        faults(soak)
        return [t, soak]
    finally:
        rclpy.try_shutdown()
