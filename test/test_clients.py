# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""FrameClient and FrameListener against a running attitude_node over real DDS: the same
answers as the service, typed errors with the service's message, and the listener's local
lookups equal to the service's to 1e-12 at the same stamps."""
import math
import threading

import numpy as np
import pytest

from frames_kin.core import errors
from support.env import require_ros
from support.rosclient import Running, stamp_ns, stream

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
