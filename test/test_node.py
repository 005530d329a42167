# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node as its own process over real DDS (loopback), checked through its interfaces
against independent computations: the core run offline on the same samples, pytransform3d and
hand-worked transport-theorem sums for the services, scipy's slerp for stamped lookups."""
import math
import signal

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig
from frames_kin.core.frames.frames_config import load_frames
from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.geometry.euler import quaternion_from_euler321
from support.env import require_ros
from support.rosclient import FRAMES, offline, quat, Running, stamp_ns, stream
from support.rosproc import NodeProcess

T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope='module')
def ros():
    require_ros()
    import rclpy
    from rclpy.node import Node
    rclpy.init()
    node = Node('frames_kin_test_client')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture
def node(ros):
    n = Running(ros, '-p', 'integrator:=magnus4')
    yield n.proc, n.c
    n.close()


def test_outputs_equal_the_core_offline(node):
    _, c = node
    samples = stream()
    assert c.send_stream(samples)
    assert c.spin(5.0, lambda: min(len(c.pose), len(c.euler), len(c.imu), len(c.enu), len(c.twist)) >= len(samples))
    # every topic carries exactly one message per accepted sample, in order, with its stamp
    for topic in (c.pose, c.euler, c.imu, c.enu, c.twist):
        assert [stamp_ns(m.header) for m in topic] == [s for s, _ in samples]
    ref, _ = offline(samples, integrator='magnus4')
    for m, (q, w) in zip(c.pose, ref):
        assert m.header.frame_id == 'ned'
        assert np.abs(np.array(quat(m.pose.orientation)) - q).max() < 1e-12
    for m, (q, _) in zip(c.euler, ref):
        # the Euler angles against scipy's ZYX decomposition of the offline attitude
        yaw, pitch, roll = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_euler('ZYX')
        assert m.header.frame_id == 'frd'
        np.testing.assert_allclose((m.vector.x, m.vector.y, m.vector.z), (roll, pitch, yaw), atol=1e-9)
    for m, (_, w) in zip(c.twist, ref):
        assert m.header.frame_id == 'frd'
        assert (m.twist.angular.x, m.twist.angular.y, m.twist.angular.z) == pytest.approx(w, abs=1e-15)
    # imu/data: imu_link in enu (REP-145), worked with scipy from the frames file's numbers:
    # enu = ned rotated 180 deg about (x+y)/sqrt2; imu_link = frd rotated 180 deg about x
    R_enu_ned = Rotation.from_rotvec(math.pi * np.array([1, 1, 0]) / math.sqrt(2))
    R_frd_imu = Rotation.from_rotvec([math.pi, 0, 0])
    for m, (q, _) in zip(c.imu, ref):
        want = R_enu_ned * Rotation.from_quat([q[1], q[2], q[3], q[0]]) * R_frd_imu
        got = Rotation.from_quat([m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w])
        assert (got.inv() * want).magnitude() < 1e-12
        assert m.orientation_covariance[0] == pytest.approx(1e-4) and m.header.frame_id == 'imu_link'
    R_frd_flu = Rotation.from_rotvec([math.pi, 0, 0])
    for m, (q, _) in zip(c.enu, ref):
        want = R_enu_ned * Rotation.from_quat([q[1], q[2], q[3], q[0]]) * R_frd_flu
        got = Rotation.from_quat([m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                                  m.pose.orientation.w])
        assert (got.inv() * want).magnitude() < 1e-12 and m.header.frame_id == 'enu'


MOUNTED = """frames:
  - {name: frd, parent: ned, dynamic: true}
  - {name: flu, parent: frd, rotation: {quaternion: [0.0, 1.0, 0.0, 0.0]}}
  - {name: enu, parent: ned, rotation: {quaternion: [0.0, 0.7071067811865476, 0.7071067811865476, 0.0]}}
  - name: imu_link
    parent: frd
    translation: [0.12, -0.34, 0.05]
    rotation: {euler_deg: [30.0, -20.0, 10.0], sequence: ZYX}
  - name: camera
    parent: flu
    translation: [0.5, 0.1, -0.2]
    rotation: {euler_deg: [90.0, 0.0, -90.0], sequence: ZYX}
"""


def test_services_against_independent_transforms(ros, tmp_path):
    # A mounted IMU (translated and rotated) and a camera: POINT, VECTOR and VELOCITY against
    # pytransform3d's TransformManager built from the same numbers, and the velocity from the
    # transport theorem written out by hand. A POINT that ignored translation fails here.
    from pytransform3d.transform_manager import TransformManager
    from pytransform3d.transformations import transform_from
    frames = tmp_path / 'frames.yaml'
    frames.write_text(MOUNTED)
    n = Running(ros, '-p', f'frames_file:={frames}')
    try:
        c = n.c
        samples = stream(80)
        assert c.send_stream(samples)
        last = samples[-1][0]
        # the topics arrive independently: wait for the twist of the last stamp too
        assert c.spin(10.0, lambda: any(stamp_ns(m.header) == last for m in c.twist))
        pose = next(m for m in c.pose if stamp_ns(m.header) == last)
        tw = next(m for m in c.twist if stamp_ns(m.header) == last)
        q = quat(pose.pose.orientation)
        w_frd = np.array((tw.twist.angular.x, tw.twist.angular.y, tw.twist.angular.z))
        R = lambda z, y, x: Rotation.from_euler('ZYX', [z, y, x], degrees=True).as_matrix()  # noqa: E731
        tm = TransformManager()
        R_ned_frd = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        tm.add_transform('frd', 'ned', transform_from(R_ned_frd, [0, 0, 0]))
        tm.add_transform('flu', 'frd', transform_from(np.diag([1.0, -1.0, -1.0]), [0, 0, 0]))
        tm.add_transform('imu_link', 'frd', transform_from(R(30, -20, 10), [0.12, -0.34, 0.05]))
        tm.add_transform('camera', 'flu', transform_from(R(90, 0, -90), [0.5, 0.1, -0.2]))
        v, p = np.array([0.3, -1.2, 2.0]), np.array([1.0, 0.5, -0.25])
        for src, tgt in (('imu_link', 'ned'), ('camera', 'imu_link'), ('ned', 'camera')):
            T = tm.get_transform(src, tgt)
            Rm, t = T[:3, :3], T[:3, 3]
            res = [c.transform(src, tgt, k, v, p) for k in (0, 1, 2)]
            assert all(r.success for r in res), [r.message for r in res]
            got = [np.array((r.vector.x, r.vector.y, r.vector.z)) for r in res]
            np.testing.assert_allclose(got[0], Rm @ v + t, atol=1e-9)          # POINT: R v + t
            np.testing.assert_allclose(got[1], Rm @ v, atol=1e-9)              # VECTOR: R v
            # VELOCITY of a point at p moving with v in src, seen from tgt. Only the body edge turns
            # (w_frd_ned, about the common origin), so a body-fixed point at r (ned) moves with
            # w x r: v_seen_from_tgt = R_tgt_ned (R_ned_src v + w_src x r - w_tgt x r).
            T_ned_src, T_ned_tgt = tm.get_transform(src, 'ned'), tm.get_transform(tgt, 'ned')
            w_ned = tm.get_transform('frd', 'ned')[:3, :3] @ w_frd
            body = {'imu_link', 'camera'}
            w_src = w_ned if src in body else np.zeros(3)
            w_tgt = w_ned if tgt in body else np.zeros(3)
            r_ned = T_ned_src[:3, :3] @ p + T_ned_src[:3, 3]
            want_v = T_ned_tgt[:3, :3].T @ (T_ned_src[:3, :3] @ v + np.cross(w_src, r_ned) - np.cross(w_tgt, r_ned))
            np.testing.assert_allclose(got[2], want_v, atol=1e-9)
            # the time the transform holds for: the latest sample through the body, any for static
            assert all(stamp_ns(r.stamp) == (0 if {src, tgt} <= body else last) for r in res)
    finally:
        n.close()


def test_stamped_lookups_interpolate_and_refuse_outside_history(ros):
    n = Running(ros, '-p', 'history_s:=0.2')
    try:
        c = n.c
        samples = stream(100)                    # 0.5 s at 200 Hz; 0.2 s of history kept
        assert c.send_stream(samples)
        poses = {stamp_ns(m.header): quat(m.pose.orientation) for m in c.pose}
        a, b = samples[-5][0], samples[-4][0]
        mid = a + (b - a) // 3
        res = c.transform('frd', 'ned', 1, (1.0, 0.0, 0.0), stamp=mid)
        assert res.success, res.message
        # scipy's slerp on times relative to a (ns since the epoch lose 256 ns in float64)
        slerp = Slerp([0.0, float(b - a)], Rotation.from_quat([[*poses[s][1:], poses[s][0]] for s in (a, b)]))
        np.testing.assert_allclose((res.vector.x, res.vector.y, res.vector.z),
                                   slerp([float(mid - a)]).apply([1.0, 0.0, 0.0])[0], atol=1e-12)
        assert stamp_ns(res.stamp) == mid
        for when, side in ((samples[10][0], 'past'), (samples[-1][0] + 10_000_000, 'future')):
            res = c.transform('frd', 'ned', 1, (1.0, 0.0, 0.0), stamp=when)
            assert not res.success and 'extrapolate' in res.message and side in res.message, res.message
    finally:
        n.close()


def test_set_and_reset_show_at_once_and_in_the_next_pose(node):
    _, c = node
    samples = stream(40)
    assert c.send_stream(samples)
    last = samples[-1][0]
    for mode, value in ((c.SA.Request.QUATERNION, quaternion_from_euler321(0.1, -0.2, 0.3)),
                        (c.SA.Request.EULER_DEG, (10.0, 20.0, 90.0))):
        req = c.SA.Request(mode=mode)
        if mode == c.SA.Request.QUATERNION:
            req.orientation.w, req.orientation.x, req.orientation.y, req.orientation.z = value
            want = value
        else:
            req.euler_deg.x, req.euler_deg.y, req.euler_deg.z = value
            want = quaternion_from_euler321(*(math.radians(x) for x in value))
        n0 = len(c.pose)
        res = c.call(c.sa, req)
        assert res.success and Q.angle_between(quat(res.orientation), want) < 1e-12
        # published at once, at the last stamp, with no IMU sample sent
        assert c.spin(5.0, lambda: len(c.pose) > n0)
        assert stamp_ns(c.pose[-1].header) == last and Q.angle_between(quat(c.pose[-1].pose.orientation), want) < 1e-12
        tv = c.transform('frd', 'ned', 1, (1.0, 0.0, 0.0))
        got_v = (tv.vector.x, tv.vector.y, tv.vector.z)
        assert tv.success and np.allclose(got_v, Q.rotate_vector(want, (1.0, 0.0, 0.0)), atol=1e-12)
    # the next samples integrate from the set attitude: the core fed the same samples and
    # the same set gives the same poses
    more = stream(20, t0=last + 5_000_000)
    assert c.send_stream(more)
    mount = load_frames(FRAMES).lookup('frd', 'imu_link')
    it = AttitudeIntegrator(IntegratorConfig(integrator='magnus4'))
    for st, w in samples:
        it.update(st, mount.vector(w))
    it.set_attitude(quaternion_from_euler321(0.1, -0.2, 0.3))
    it.set_attitude(want)
    got = {stamp_ns(m.header): quat(m.pose.orientation) for m in c.pose}
    for st, w in more:
        it.update(st, mount.vector(w))
        assert np.abs(np.array(got[st]) - it.q_at_stamp).max() < 1e-12
    assert Q.angle_between(got[more[-1][0]], want) > 1e-3            # it moved on from the set
    # reset: the next pose starts from the initial attitude (identity)
    assert c.call(c.reset, c.Trigger.Request()).success
    later = stream(30, t0=last + 10_000_000_000)
    assert c.send_stream(later)
    ref, _ = offline(later, integrator='magnus4')
    got = {stamp_ns(m.header): quat(m.pose.orientation) for m in c.pose}
    for s, (q, _) in zip([x for x, _ in later], ref):
        assert np.abs(np.array(got[s]) - q).max() < 1e-12


def test_bad_input_counted_and_node_alive(node):
    proc, c = node
    samples = stream(40)
    assert c.send_stream(samples[:20])
    s = samples[19][0]
    bad = [((s + 1000, (math.nan, 0.0, 0.0)), {}), ((s + 2000, (0.1, 0.0, 0.0)), {'cov0': -1.0}),
           ((0, (0.1, 0.0, 0.0)), {}), ((s, (0.1, 0.0, 0.0)), {}), ((s - 1000, (0.1, 0.0, 0.0)), {}),
           ((s + 3000, (99.0, 0.0, 0.0)), {}), ((s + 4000, (0.1, 0.0, 0.0)), {'frame': 'nowhere'}),
           ((s + 5000, (0.1, 0.0, 0.0)), {'frame': ''})]
    for (st, w), kw in bad:
        c.send(st, w, **kw)
        c.spin(0.02)
    assert c.send_stream(samples[20:])
    want = {'count_non_finite': '1', 'count_no_rates': '1', 'count_zero_stamp': '1',
            'count_duplicate_stamp': '1', 'count_backwards_stamp': '1', 'count_saturated': '1',
            'count_unknown_frame': '2', 'received': '48', 'rejected': '8', 'count_accepted': '40'}
    assert c.spin(5.0, lambda: all(c.values().get(k) == v for k, v in want.items())), c.values()
    assert proc.proc.poll() is None
    ref, _ = offline(samples, integrator='magnus4')
    assert len(c.pose) == 40 and np.abs(np.array(quat(c.pose[-1].pose.orientation)) - ref[-1][0]).max() < 1e-12
    # each reason is logged once (throttled), with what it means
    for reason in ('non_finite', 'no_rates', 'zero_stamp', 'duplicate_stamp', 'backwards_stamp', 'saturated',
                   'unknown_frame'):
        assert proc.wait_for(rf'\[WARN\].*IMU sample {reason}:', 5.0), (reason, proc.err)


def test_sigterm_exits_cleanly_within_2s(ros):
    n = Running(ros)
    assert n.c.send_stream(stream(20))
    dt, rc, out, err = n.proc.stop(signal.SIGTERM)
    n.c.destroy()
    assert dt < 2.0 and rc == 0 and 'Traceback' not in err, (dt, rc, err)
    proc = NodeProcess()
    assert proc.wait_up()
    dt, rc, out, err = proc.stop(signal.SIGINT)
    assert dt < 2.0 and 'Traceback' not in err, (dt, rc, err)


def test_use_sim_time_and_clock_jump_back(ros):
    from rosgraph_msgs.msg import Clock
    n = Running(ros, '-p', 'use_sim_time:=true')
    c = n.c
    clock = ros.create_publisher(Clock, '/clock', 10)

    def tick(ns):
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(ns, 1_000_000_000)
        clock.publish(m)
    try:
        assert c.spin(10.0, lambda: clock.get_subscription_count() > 0)
        samples = stream(40)
        for s, w in samples:
            tick(s)
            c.send(s, w)
            c.spin(0.01)
        assert c.spin(5.0, lambda: len(c.pose) == 40), (len(c.pose), c.values(), n.proc.err[-3000:])
        req = c.TV.Request(source_frame='frd', target_frame='ned', kind=1)
        assert c.call(c.tv, req).success
        # /clock jumps back 100 s (a bag loop): the node resets, the history is gone
        back = samples[-1][0] - 100 * 10 ** 9
        for k in range(10):
            tick(back + k * 10 ** 7)
            c.spin(0.05)
        assert n.proc.wait_for('clock jumped back', 10.0)
        res = c.call(c.tv, req)
        assert not res.success and 'no data yet' in res.message, res.message
        later = [(back + k * 5_000_000, w) for k, (s, w) in enumerate(samples[:5])]
        n0 = len(c.pose)
        for s, w in later:
            tick(s)
            c.send(s, w)
            c.spin(0.01)
        assert c.spin(5.0, lambda: len(c.pose) == n0 + 5)
        ref, _ = offline(later)
        assert np.abs(np.array(quat(c.pose[-1].pose.orientation)) - ref[-1][0]).max() < 1e-12
    finally:
        ros.destroy_publisher(clock)
        n.close()


def test_every_diagnostics_value(ros):
    # each key of the status against what this test sent
    n = Running(ros, '-p', 'integrator:=exp', '-p', 'gyro_bias:=[0.001, -0.002, 0.003]', '-p', 'no_data_timeout:=5.0',
                diag=0.25)
    try:
        c = n.c
        samples = stream(100)
        for k, (s, w) in enumerate(samples):
            c.send(s, w)
            if k % 20 == 3:
                c.send(s + 1, (math.nan, 0.0, 0.0))
            if k % 33 == 5:
                c.send(s + 2, w, frame='nowhere')
            c.spin(0.004)
        assert c.spin(5.0, lambda: c.values().get('count_accepted') == '100'), c.values()
        busy = c.values()
        k0 = len(c.diag)
        assert c.spin(3.0, lambda: len(c.diag) > k0 + 2)         # idle periods after the stream
        v = c.values()
        from frames_kin.core.attitude.integrator import EVENTS, REJECT_REASONS
        want = {'integrator': 'exp', 'rate_model': 'instantaneous', 'last_dt_s': '0.005000000',
                'received': '108', 'rejected': '8', 'window_received': '0', 'window_accepted': '0',
                'bias_rad_s': '0.001 -0.002 0.003', 'initialized': 'True', 'imu_publishers': '1',
                'pose_subscribers': '1', 'count_accepted': '100', 'count_non_finite': '5',
                'count_unknown_frame': '3', 'count_malformed': '0', 'input_rate_hz': '0.00',
                'service_responses': '0'}
        want.update({f'count_{r}': '0' for r in REJECT_REASONS + EVENTS if f'count_{r}' not in want})
        assert {k: v.get(k) for k in want} == want
        assert set(v) == set(want) | {'time_since_last_sample_s'}, set(v) ^ (set(want) | {'time_since_last_sample_s'})
        assert float(v['time_since_last_sample_s']) > float(busy['time_since_last_sample_s']) >= 0.0
        assert float(busy['input_rate_hz']) > 0.0 or int(busy['window_received']) == 0
        assert c.diag[-1].level == b'\x00' and c.diag[-1].hardware_id == 'imu_link'
    finally:
        n.close()


def test_failures_carry_tf2s_error_codes_and_the_client_raises_their_types(ros):
    # each refusal of transform_vector and set_attitude with its code (tf2_msgs/TF2Error's
    # numbers) and its text; FrameClient raises the core type the code names
    from frames_kin.core import errors
    from frames_kin.ros.client import FrameClient
    from frames_kin_interfaces.srv import SetAttitude, TransformVector
    from geometry_msgs.msg import TransformStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage
    R = TransformVector.Response
    # a detached tree on /tf_static: island is in the registry but joined to nothing of ours
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = ros.create_publisher(TFMessage, '/tf_static', latched)
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id, t.transform.rotation.w = 'map', 'island', 1.0
    pub.publish(TFMessage(transforms=[t]))
    n = Running(ros, '-p', 'tf_listen:=true', '-p', 'history_s:=0.2')
    fc = FrameClient(ros)
    try:
        c = n.c
        samples = stream(100)
        assert c.send_stream(samples)
        cases = [(('nowhere', 'ned', 1), R.LOOKUP_ERROR, errors.FrameLookupError),
                 (('frd', 'ned', 1, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), samples[5][0]), R.EXTRAPOLATION_ERROR,
                  errors.ExtrapolationError),
                 (('frd', 'ned', 7), R.INVALID_ARGUMENT_ERROR, errors.InvalidInputError),
                 (('frd', 'ned', 1, (math.nan, 0.0, 0.0)), R.INVALID_ARGUMENT_ERROR, errors.InvalidInputError)]
        # the detached frame: its edge arrives over /tf_static, then the pair is not connected
        assert c.spin(10.0, lambda: c.transform('island', 'map', 1).success)
        cases.append((('island', 'ned', 1), R.CONNECTIVITY_ERROR, errors.ConnectivityError))
        for args, code, exc in cases:
            res = c.transform(*args)
            assert not res.success and res.error_code == code and res.message, (args, res.error_code, res.message)
            if args[2] in (0, 1) and len(args) <= 4:
                with pytest.raises(exc):
                    fc.transform_vector(args[0], args[1], args[3] if len(args) > 3 else (1.0, 0.0, 0.0))
        ok = c.transform('imu_link', 'ned', 1, (1.0, 0.0, 0.0))
        assert ok.success and ok.error_code == R.NO_ERROR
        req = SetAttitude.Request(mode=SetAttitude.Request.QUATERNION)
        req.orientation.w = 2.0                                     # off unit norm
        res = c.call(c.sa, req)
        assert not res.success and res.error_code == SetAttitude.Response.INVALID_ARGUMENT_ERROR
        req.orientation.w = 1.0
        res = c.call(c.sa, req)
        assert res.success and res.error_code == SetAttitude.Response.NO_ERROR
    finally:
        fc.destroy()
        ros.destroy_publisher(pub)
        n.close()
