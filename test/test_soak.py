# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Load and fault tests of attitude_node (a short version runs with every test run; the long
one with ``scripts/test.sh -m soak``)."""
import math
import random
import signal
import time

import numpy as np
import pytest

from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig
from frames_kin.core.frames.frames_config import load_frames
from support.env import REPO
from support.rosproc import NodeProcess

RATED_HZ = 400
#: The default suite's no-loss check runs at half the rated rate: CI machines are shared (it
#: must pass with another process keeping one core busy); the rated rate is in the soak test
#: and the benchmark.
SHARED_HZ = 200


@pytest.fixture(scope='module')
def ros(ros_context):
    return ros_context


def load_run(seconds, rate_hz=RATED_HZ):
    from support.loadgen import Driver, HammerProcess, rss_mb
    proc = NodeProcess('-p', 'diagnostics_period:=0.5')
    ham = HammerProcess(3)                # the other nodes of the robot: a process of their own
    try:
        d = Driver(f'soak_driver_{int(seconds)}')
        assert d.wait_matched()
        t0 = 1_900_000_000_000_000_000
        d.collect(d.stream(rate_hz, 0.5, t0))           # the attitude exists before the calls start
        ham.start()
        assert ham.wait_answers(3, timeout=30.0), 'the service clients got no answers'
        m0 = rss_mb(proc.proc.pid)
        sent = d.stream(rate_hz, seconds, t0 + 1_000_000_000)
        n, lat = d.collect(sent)
        received = int(d.node_counts().get('received', -1))
        m1 = rss_mb(proc.proc.pid)
        ham.stop()
        responses = int(d.node_counts().get('service_responses', -1))      # after the last call
        d.close()
        alive = proc.proc.poll() is None
    finally:
        ham.close()
        dt, rc, out, err = proc.stop()
    print(f'load {seconds:g} s: node received {received}/{len(sent)}, outputs {n}, '
          f'{ham.answers}/{ham.calls} calls, memory {m0:.1f} -> {m1:.1f} MB')
    primed = int(0.5 * rate_hz)
    assert alive and received == primed + len(sent) and n == len(sent), (received, n, len(sent))
    # unanswered calls with the node's own count of responses and its warnings tell a request
    # that never reached the node from a response that never reached the client
    assert ham.calls > 100 and ham.answers == ham.calls and ham.failures == 0, (
        ham.answers, ham.calls, ham.failures, ham.lost, responses,
        [line for line in err.splitlines() if '[INFO]' not in line][:10])
    assert m1 - m0 < 10.0
    assert '[ERROR]' not in err and 'Traceback' not in err, err


def test_load_short(ros):
    load_run(10.0, SHARED_HZ)


@pytest.mark.soak
def test_load_60s(ros):
    load_run(60.0)


def test_bad_input_at_volume_equals_clean_run(ros):
    from support.loadgen import Driver
    proc = NodeProcess('-p', 'diagnostics_period:=0.2')
    classes = ['nan', 'cov', 'zero', 'dup', 'back', 'sat', 'frame']
    want = {'nan': 'non_finite', 'cov': 'no_rates', 'zero': 'zero_stamp', 'dup': 'duplicate_stamp',
            'back': 'backwards_stamp', 'sat': 'saturated', 'frame': 'unknown_frame'}
    counts = dict.fromkeys(classes, 0)
    rng = random.Random(4)
    try:
        d = Driver('bad_volume')
        assert d.wait_matched()
        good, stream = [], []
        t0 = 1_950_000_000_000_000_000
        for k in range(1500):
            s = t0 + k * 5_000_000
            w = (0.2 * math.sin(k / 50), 0.1, -0.3 * math.cos(k / 70))
            stream.append(('good', s, w))
            good.append((s, w))
            if rng.random() < 0.3:
                c = rng.choice(classes)
                counts[c] += 1
                stream.append((c, s, w))
        last = None
        for kind, s, w in stream:
            m = d.Imu()
            m.header.frame_id = 'imu_link'
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
            stamp = s
            if kind == 'nan':
                m.angular_velocity.y, stamp = math.nan, s + 1
            elif kind == 'cov':
                m.angular_velocity_covariance[0], stamp = -1.0, s + 1
            elif kind == 'zero':
                stamp = 0
            elif kind == 'dup':
                stamp = last
            elif kind == 'back':
                stamp = last - 1_000_000
            elif kind == 'sat':
                m.angular_velocity.x, stamp = 1e3, s + 1
            elif kind == 'frame':
                m.header.frame_id, stamp = 'no_such_frame', s + 1
            if kind == 'good':
                last = s
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            d.pub.publish(m)
            time.sleep(0.0015)
        n, _ = d.collect({s: 0 for s, _ in good}, timeout=5)
        assert n == len(good)
        got_counts = d.node_counts()
        d.close()
        for c, key in want.items():
            assert int(got_counts[f'count_{key}']) == counts[c], (c, got_counts)
        # the node's final attitude vs the core on the good samples only
        from frames_kin_interfaces.srv import ListFrames
        node = ros.create_node('bad_volume_check')
        cli = node.create_client(ListFrames, 'list_frames')
        assert cli.wait_for_service(timeout_sec=10)
        fut = cli.call_async(ListFrames.Request())
        ros.spin_until_future_complete(node, fut, timeout_sec=5)
        import yaml
        frd = yaml.safe_load(fut.result().yaml)['frd']
        node.destroy_node()
    finally:
        _, rc, out, err = proc.stop()
    mount = load_frames(REPO / 'config' / 'frames.yaml').lookup('frd', 'imu_link')
    it = AttitudeIntegrator(IntegratorConfig())
    for s, w in good:
        it.update(s, mount.vector(w))
    got = np.array(frd['quaternion_wxyz'])
    assert np.abs(got - np.array(it.q)).max() < 1e-12
    assert frd['most_recent_stamp_ns'] == good[-1][0]


def test_service_fuzz(ros):
    from scipy.spatial.transform import Rotation

    from frames_kin_interfaces.srv import TransformVector
    proc = NodeProcess()
    rng = random.Random(11)
    # No IMU sample is sent: paths through the dynamic frd edge have no data; paths inside the
    # world group or inside the body group are static and must be answered right.
    world = {'ned': Rotation.identity(), 'enu': Rotation.from_rotvec(math.pi * np.array([1, 1, 0]) / math.sqrt(2))}
    body = {'frd': Rotation.identity(), 'flu': Rotation.from_rotvec([math.pi, 0, 0]),
            'imu_link': Rotation.from_rotvec([math.pi, 0, 0]), 'base_link': Rotation.from_rotvec([math.pi, 0, 0]),
            'imu_frd': Rotation.identity()}
    known = {**world, **body}
    names = list(known) + ['', 'x' * 5000, 'nö_ünïcode_帧', '/ned', 'ned ', '\t']
    vals = [0.0, 1.0, -2.5, 1e3, -1e308, 1e308, math.nan, math.inf, -math.inf, 1e-320]
    from rclpy.executors import SingleThreadedExecutor
    node = ros.create_node('fuzzer')
    ex = SingleThreadedExecutor()
    ex.add_node(node)

    def wait(fut, timeout):
        # the node's own executor, spun until the reply: rclpy.spin_until_future_complete gets
        # slower with every call (docs/node.md), 1500 calls took minutes on a loaded machine
        t_end = time.monotonic() + timeout
        while not fut.done() and time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.05)
    checked = 0
    try:
        cli = node.create_client(TransformVector, 'transform_vector')
        assert cli.wait_for_service(timeout_sec=20)
        # wait_for_service sees the request path only; until DDS has matched the reply path too,
        # a reply can be lost. Seen once with a core kept busy: request 0 had no answer within
        # 5 s (the cause inferred). One plain request, re-sent until answered, makes sure the
        # node answers before the fuzzing counts anything.
        for _ in range(10):
            fut = cli.call_async(TransformVector.Request(source_frame='ned', target_frame='enu'))
            wait(fut, 2.0)
            if fut.done():
                break
            cli.remove_pending_request(fut)
        assert fut.done(), 'transform_vector never answered a plain request'
        answered = 0
        for k in range(1500):
            if k % 2:                   # every other request well-formed, the rest anything
                r = TransformVector.Request(source_frame=rng.choice(list(known)), target_frame=rng.choice(list(known)),
                                            kind=rng.choice([0, 1, 2]))
                r.vector.x, r.vector.y, r.vector.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
                r.point.x, r.point.y, r.point.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
            else:
                r = TransformVector.Request(source_frame=rng.choice(names), target_frame=rng.choice(names),
                                            kind=rng.choice([0, 1, 2, 3, 255]))
                r.vector.x, r.vector.y, r.vector.z = (rng.choice(vals) for _ in range(3))
                r.point.x, r.point.y, r.point.z = (rng.choice(vals) for _ in range(3))
            r.stamp.sec, r.stamp.nanosec = rng.choice([0, 0, 0, 1, 2 ** 31 - 1]), rng.choice([0, 999_999_999])
            fut = cli.call_async(r)
            wait(fut, 5.0)
            res = fut.result()
            assert res is not None, f'request {k} unanswered'
            answered += 1
            src, tgt = r.source_frame, r.target_frame
            v = np.array((r.vector.x, r.vector.y, r.vector.z))
            pt = np.array((r.point.x, r.point.y, r.point.z))
            # `point` is read (and must be finite) for VELOCITY (2) only
            finite = np.all(np.isfinite(v)) and (r.kind != 2 or np.all(np.isfinite(pt)))
            if r.kind > 2 or src not in known or tgt not in known or not finite:
                assert not res.success and res.message, (k, r, res)
                continue
            same_group = ({src, tgt} <= set(world)) or ({src, tgt} <= set(body))
            if not same_group:
                assert not res.success and 'no data yet' in res.message, (k, res.message)
                continue
            with np.errstate(over='ignore', invalid='ignore'):
                want = (known[tgt].inv() * known[src]).apply(v)      # static: R v, no translation, w = 0
            if max(np.max(np.abs(v)), np.max(np.abs(pt)) if r.kind == 2 else 0.0) > 1e300:
                # near the float limit the rotation's intermediate terms may overflow: then it is
                # refused with the reason, else answered finite
                assert res.success or 'overflowed' in res.message, (k, res.message)
                continue
            assert res.success, (k, src, tgt, res.message)
            np.testing.assert_allclose((res.vector.x, res.vector.y, res.vector.z), want,
                                       rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(v))))
            checked += 1
        assert answered == 1500 and proc.proc.poll() is None
        assert checked > 300, checked                             # valid requests were in the mix
    finally:
        ex.shutdown()
        node.destroy_node()
        _, rc, out, err = proc.stop()
    assert 'Traceback' not in err


def test_publisher_restart_burst_and_sigterm_under_load(ros, tmp_path):
    import subprocess
    import sys
    from frames_kin.tools.simulate import main as simulate
    from support.loadgen import Driver, ServiceHammer
    t0 = 1_960_000_000_000_000_000
    bag = tmp_path / 'sim'
    assert simulate(['tumbling', '-o', str(bag), '--rate', str(RATED_HZ), '--duration', '10',
                     '--frame-id', 'imu_link', '--start', str(t0 * 1e-9)]) == 0
    proc = NodeProcess('-p', 'diagnostics_period:=0.2')
    try:
        d = Driver('observer')
        assert d.wait_matched()
        # a publisher process killed mid-stream (SIGKILL: no goodbye), then another one
        play = subprocess.Popen([sys.executable, '-m', 'frames_kin.tools.play', str(bag), '--topics', '/imu/data_raw',
                                 '--wait-subscribers', '1'], cwd=REPO, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        t_end = time.monotonic() + 30
        while time.monotonic() < t_end and len(d.recv) < 400:
            time.sleep(0.05)
        play.kill()
        play.wait(timeout=10)
        got_first = len(d.recv)
        assert 400 <= got_first < 4000 and proc.proc.poll() is None
        time.sleep(2.0)                                            # silence longer than max_dt
        d.close()
        d = Driver('second_publisher')
        assert d.wait_matched()
        sent = d.stream(2000, 0.5, t0 + 20_000_000_000)            # a burst after the silence
        n, _ = d.collect(sent, timeout=5)
        counts = d.node_counts()
        assert n > 0 and proc.proc.poll() is None
        assert int(counts['count_gap_restart']) >= 1, counts
        ham = ServiceHammer(2)
        ham.start()
        import threading
        th = threading.Thread(target=d.stream, args=(RATED_HZ, 3.0, t0 + 30_000_000_000), daemon=True)
        th.start()
        t_end = time.monotonic() + 20       # under load: the new stream's outputs and the calls' answers flow

        def loaded():
            return ham.answers >= 2 and sum(1 for s in list(d.recv) if s >= t0 + 30_000_000_000) >= 50
        while time.monotonic() < t_end and not loaded():
            time.sleep(0.02)
        dt, rc, out, err = proc.stop(signal.SIGTERM)               # SIGTERM under load
        th.join(timeout=10)
        ham.stop()
        d.close()
    finally:
        if proc.proc.poll() is None:
            proc.stop()
    assert dt < 2.0 and rc == 0 and 'Traceback' not in err, (dt, rc, err)
