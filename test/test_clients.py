# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""FrameClient and FrameListener against a running attitude_node over real DDS: the same
answers as the service, typed errors with the service's message, and the listener's local
lookups equal to the service's to 1e-12 at the same stamps."""
import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from frames_kin.core import errors
from support.env import require_ros
from support.rosclient import Running, stamp_ns, stream, T0

MOUNTED = """frames:
  - {name: frd, parent: ned, dynamic: true}
  - {name: flu, parent: frd, rotation: {quaternion: [0.0, 1.0, 0.0, 0.0]}}
  - {name: enu, parent: ned, rotation: {quaternion: [0.0, 0.7071067811865476, 0.7071067811865476, 0.0]}}
  - {name: imu_link, parent: frd, translation: [0.12, -0.34, 0.05], rotation: {euler_deg: [30.0, -20.0, 10.0]}}
  - {name: camera, parent: flu, translation: [0.5, 0.1, -0.2], rotation: {euler_deg: [90.0, 0.0, -90.0]}}
"""
PAIRS = [('imu_link', 'ned'), ('camera', 'enu'), ('ned', 'camera'), ('camera', 'imu_link'), ('enu', 'flu')]


@pytest.fixture(scope='module')
def ros():
    require_ros()
    import rclpy
    from rclpy.node import Node
    rclpy.init()
    node = Node('frames_kin_client_user')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture(scope='module')
def running(ros, tmp_path_factory):
    f = tmp_path_factory.mktemp('clients') / 'frames.yaml'
    f.write_text(MOUNTED)
    n = Running(ros, '-p', f'frames_file:={f}')
    try:
        assert n.c.send_stream(stream(200))
        yield n
    finally:
        n.close()


def test_frame_client_equals_the_service_and_raises_typed_errors(ros, running):
    from frames_kin.ros.client import FrameClient
    c = running.c
    fc = FrameClient(ros)
    try:
        assert fc.wait_for_service(10.0)
        v, p = (0.3, -1.2, 2.0), (1.0, 0.5, -0.25)
        for src, tgt in PAIRS:
            for kind, call in ((0, lambda: fc.transform_point(src, tgt, v)),
                               (1, lambda: fc.transform_vector(src, tgt, v)),
                               (2, lambda: fc.transform_velocity(src, tgt, v, p))):
                got = call()
                res = c.transform(src, tgt, kind, v, p)
                assert res.success and got == (res.vector.x, res.vector.y, res.vector.z), (src, tgt, kind)
        # typed errors carrying the service's message
        with pytest.raises(errors.FrameLookupError, match="'nope' does not exist"):
            fc.transform_vector('nope', 'ned', (1.0, 0.0, 0.0))
        old = c.pose[0].header
        with pytest.raises(errors.ExtrapolationError, match='extrapolate into the past'):
            fc.transform_vector('frd', 'ned', (1.0, 0.0, 0.0), stamp=stamp_ns(old) - 10 ** 9)
        with pytest.raises(errors.InvalidInputError, match='non-finite'):
            fc.transform_vector('frd', 'ned', (math.nan, 0.0, 0.0))
        # a stamp within the history: the answer holds for that stamp
        s = stamp_ns(c.pose[-10].header)
        fc.transform_vector('frd', 'ned', (1.0, 0.0, 0.0), stamp=s)
        assert fc.last_stamp_ns == s
    finally:
        fc.destroy()


def test_frame_client_works_however_the_caller_spins(ros, running):
    # the caller's node spun by an executor thread (sync client pattern) or not at all
    from rclpy.executors import SingleThreadedExecutor

    from frames_kin.ros.client import FrameClient
    ex = SingleThreadedExecutor()
    ex.add_node(ros)
    stop = threading.Event()
    th = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)],
                          daemon=True)
    th.start()
    fc = FrameClient(ros)
    try:
        assert fc.wait_for_service(10.0)
        got = [fc.transform_vector('flu', 'frd', (1.0, 2.0, 3.0)) for _ in range(20)]
        assert all(np.allclose(g, (1.0, -2.0, -3.0), atol=1e-15) for g in got)
    finally:
        stop.set()
        th.join(timeout=5)
        ex.remove_node(ros)
        fc.destroy()


def test_no_server_and_timeout_are_typed(ros):
    from frames_kin.ros.client import FrameClient, ServiceUnavailable
    fc = FrameClient(ros, service='/nobody/transform_vector')
    try:
        assert not fc.wait_for_service(0.3)
        with pytest.raises(ServiceUnavailable, match='no server'):
            fc.transform_point('a', 'b', (0.0, 0.0, 0.0))
    finally:
        fc.destroy()


def test_a_late_reply_is_not_the_answer_to_the_next_call(ros):
    # a stand-in transform_vector server in this process that answers its first call after the
    # client's timeout: the second call must get its own answer (its vector echoed), not the
    # late reply to the first, which arrives while it waits
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from frames_kin.ros.client import FrameClient, ServiceTimeout
    from frames_kin_interfaces.srv import TransformVector
    server = rclpy.create_node('late_transform_vector', context=ros.context)
    calls = []

    def answer(req, res):
        calls.append(req.vector.x)
        if len(calls) == 1:
            time.sleep(1.5)                      # past the first call's 0.3 s
        res.success = True
        res.vector.x, res.vector.y, res.vector.z = req.vector.x, req.vector.y, req.vector.z
        return res
    server.create_service(TransformVector, 'late_tv', answer)
    ex = SingleThreadedExecutor(context=ros.context)
    ex.add_node(server)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)
    th = threading.Thread(target=spin, daemon=True)
    th.start()
    fc = FrameClient(ros, service='late_tv')
    try:
        assert fc.wait_for_service(10.0)
        with pytest.raises(ServiceTimeout):
            fc.transform_vector('a', 'b', (1.0, 0.0, 0.0), timeout=0.3)
        # sent while the server still sleeps on the first: its reply to the first comes first
        assert fc.transform_vector('a', 'b', (2.0, 0.0, 0.0), timeout=10.0) == (2.0, 0.0, 0.0)
        assert fc.transform_vector('a', 'b', (3.0, 0.0, 0.0), timeout=10.0) == (3.0, 0.0, 0.0)
        assert calls == [1.0, 2.0, 3.0]
    finally:
        fc.destroy()
        stop.set()
        th.join(timeout=5)
        ex.remove_node(server)
        server.destroy_node()


def test_frame_listener_answers_locally_like_the_service(ros, running):
    from frames_kin.ros.client import FrameListener
    c = running.c
    fl = FrameListener(ros, history_s=10.0)
    try:
        more = stream(100, t0=stamp_ns(c.pose[-1].header) + 5_000_000)
        assert c.send_stream(more)
        assert fl.wait(10.0)
        last = more[-1][0]
        # until the listener has the last sample (it follows the topics on its own thread)
        assert c.spin(5.0, lambda: fl.tree._edges['frd'].hist and fl.tree._edges['frd'].hist[-1][0] == last)
        v, p = (0.3, -1.2, 2.0), (1.0, 0.5, -0.25)
        stamps = [0, last, more[-30][0], (more[-20][0] + more[-19][0]) // 2]
        for src, tgt in PAIRS:
            for st in stamps:
                want = [c.transform(src, tgt, k, v, p, stamp=st) for k in (0, 1, 2)]
                assert all(w.success for w in want), [w.message for w in want]
                got = (fl.transform_point(src, tgt, v, st), fl.transform_vector(src, tgt, v, st),
                       fl.transform_velocity(src, tgt, v, p, st))
                for g, w in zip(got, want):
                    np.testing.assert_allclose(g, (w.vector.x, w.vector.y, w.vector.z), rtol=0, atol=1e-12)
        with pytest.raises(errors.FrameLookupError):
            fl.transform_vector('nope', 'ned', v)
        assert fl.world == 'ned' and fl.body == 'frd'
        assert fl.samples >= 90, fl.samples              # (a reliable queue of 100 may drop a few in a burst)
    finally:
        fl.destroy()


def _rot(q):
    from scipy.spatial.transform import Rotation
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


def _latest_or_none(fl, target, source):
    try:
        return fl.lookup(target, source)
    except errors.ExtrapolationError:
        return None


def test_frame_listener_follows_tf_edges_and_says_when_data_is_stale(ros, running):
    # Found in use: a dynamic frame the node has from /tf (tf_listen) never answered in the
    # listener ('no data yet'), and with the node down the listener went on giving the last
    # attitude as the current one. The oracle: the publisher's lidar turns about z at OMEGA.
    from scipy.spatial.transform import Rotation

    from frames_kin.ros.client import FrameListener
    from support.tf_publisher import OMEGA, spawn
    pub = spawn(T0, 120.0)
    fl = None
    n = Running(ros, '-p', 'tf_listen:=true', ns='/tfl')
    try:
        c = n.c
        assert c.spin(20.0, lambda: 'lidar' in c.call(c.lf, c.LF.Request()).frames)
        fl = FrameListener(ros, prefix='/tfl', max_age_s=1.0)
        samples = []
        for k in range(20):                                # until the listener's subscriptions match
            samples = stream(20, t0=T0 + k * 200_000_000)
            assert c.send_stream(samples)
            if fl.wait(0.5):
                break
        assert fl.wait(0.0)
        assert c.spin(10.0, lambda: _latest_or_none(fl, 'base_link', 'lidar') is not None)
        for _ in range(3):                                 # at three of the publisher's stamps
            s = fl.tree.latest_stamp('base_link', 'lidar')
            m = fl.lookup('base_link', 'lidar', stamp=s)
            want = Rotation.from_rotvec([0.0, 0.0, OMEGA * (s - T0) * 1e-9])
            assert (_rot(m.q).inv() * want).magnitude() < 1e-12
            np.testing.assert_allclose(m.p, (0.1, 0.0, 0.2), atol=1e-15)
            r = c.transform('lidar', 'base_link', 1, vector=(1.0, 0.0, 0.0), stamp=s)    # the node agrees
            assert r.success, r.message
            np.testing.assert_allclose(fl.transform_vector('lidar', 'base_link', (1.0, 0.0, 0.0), stamp=s),
                                       (r.vector.x, r.vector.y, r.vector.z), rtol=0, atol=1e-12)
            assert c.spin(5.0, lambda: fl.tree.latest_stamp('base_link', 'lidar') > s)
        # the /tf source stops: its edge goes stale at the latest; a stamp of its history still
        # answers, and so do static paths
        pub.terminate()
        pub.wait(timeout=30)
        s = fl.tree.latest_stamp('base_link', 'lidar')
        assert c.spin(20.0, lambda: _latest_or_none(fl, 'base_link', 'lidar') is None)
        with pytest.raises(errors.StaleDataError, match=r"'lidar' in 'base_link' was received .* max_age_s 1 s"):
            fl.lookup('base_link', 'lidar')
        assert fl.lookup('base_link', 'lidar', stamp=s).stamp_ns == s
        np.testing.assert_allclose(fl.transform_vector('flu', 'frd', (1.0, 2.0, 3.0)), (1.0, -2.0, -3.0), atol=1e-15)
        # the attitude: current while the node publishes, stale once it is down
        more = stream(40, t0=samples[-1][0] + 5_000_000)
        assert c.send_stream(more)
        assert c.spin(5.0, lambda: fl.tree.latest_stamp('ned', 'frd') == more[-1][0])
        q_last = fl.lookup('ned', 'frd').q                  # received well within max_age_s
        n.close()
        n = None
        assert c.spin(20.0, lambda: _latest_or_none(fl, 'ned', 'frd') is None)
        with pytest.raises(errors.StaleDataError, match=r"'frd' in 'ned'"):
            fl.transform_vector('frd', 'ned', (1.0, 0.0, 0.0))
        assert fl.lookup('ned', 'frd', stamp=more[-1][0]).q == q_last
    finally:
        if fl is not None:
            fl.destroy()
        if n is not None:
            n.close(check=False)
        if pub.poll() is None:
            pub.terminate()
            pub.wait(timeout=30)


def test_listener_left_to_rclpy_shutdown_exits_cleanly(running):
    # Found in use: rclpy.shutdown() with a FrameListener not destroyed aborted the process
    # ('terminate called without an active exception', rc 134). The context's shutdown stops it.
    code = ('import rclpy\n'
            'from frames_kin.ros.client import FrameListener\n'
            'rclpy.init()\n'
            "node = rclpy.create_node('forgetful')\n"
            'fl = FrameListener(node, timeout=30.0)\n'
            'assert fl.wait(30.0)\n'
            "print('listening', flush=True)\n"
            'rclpy.shutdown()\n'
            "print('shut down', flush=True)\n")
    for k in range(2):
        # the node publishes all the while: the listener's thread is busy when rclpy shuts down
        stop = threading.Event()

        def feed():
            t = T0 + (50 + 10 * k) * 10 ** 9
            while not stop.is_set():
                t += 5_000_000
                running.c.send(t, (0.1, -0.2, 0.3))
                time.sleep(0.005)                          # pacing only
        th = threading.Thread(target=feed, daemon=True)
        th.start()
        try:
            p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
        finally:
            stop.set()
            th.join(timeout=10)
        assert p.returncode == 0 and 'terminate called' not in p.stderr, (p.returncode, p.stderr[-2000:])
        assert p.stdout.split() == ['listening', 'shut', 'down'], p.stdout
