# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""imu/linear_acceleration and imu/linear_acceleration_world (correction on): the specific force
less gravity, in the IMU's frame and in imu_data_world_frame, against a simulated truth with
known accelerations (a trajectory with an analytic second derivative, scipy's rotations), through
the filter's own attitude, over real DDS (node == the core's array form), in the replay's bag,
and not at all with correction none."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
import yaml

from frames_kin import cdr
from frames_kin.core.geometry.earth import STANDARD_GRAVITY as G
from frames_kin.core.processing import run
from frames_kin.core.processing.linear_accel import LinearAccel
from frames_kin.paths import share_file
from frames_kin.tools import bagio
from support.aiding import incl_head_deg, R_ENU_NED, simulate, wobble
from support.node_replay import params_file, replay
from support.rosclient import Running, stamp_ns

T0 = 1_700_000_000_000_000_000
#: an IMU mounted at an odd angle on the body: q_body_sensor (what the frames file says)
R_BODY_IMU = Rotation.from_euler('ZYX', [35.0, -20.0, 110.0], degrees=True)
R0 = Rotation.from_euler('ZYX', [40.0, 8.0, -12.0], degrees=True)         # the start attitude
#: a vibration: the position's amplitudes (m) and angular frequencies (rad/s) per NED axis,
#: p = A sin(W t + PH), up to 0.84 m/s^2
A, W, PH = np.array([0.02, 0.015, 0.005]), np.array([6.0, 7.5, 9.0]), np.array([0.0, 1.0, 0.3])
NAN_AT = 700                                   # a sample whose specific force is NaN


def accel_ned(t):
    """d2p/dt2 of p(t) = A sin(W t + PH), exactly."""
    return -A * W ** 2 * np.sin(W * t + PH)


def truth(seconds=12.0, hz=200.0):
    """stamps, rates and specific force in the IMU's frame, R_frd_ned, and the known
    acceleration in ned."""
    stamps, gyro, f, _, Rt = simulate(seconds, hz, omega=wobble, accel_ned=accel_ned, R0=R0, g=G)
    a_ned = np.array([accel_ned(t) for t in (stamps - stamps[0]) * 1e-9])
    inv = R_BODY_IMU.inv()
    return stamps - stamps[0] + T0, inv.apply(gyro), inv.apply(f), Rt, a_ned


def wxyz(r):
    return r.as_quat()[..., [3, 0, 1, 2]]


@pytest.fixture(scope='module')
def frames(tmp_path_factory):
    """The installed frames file with ``imu_odd`` (R_BODY_IMU) on frd."""
    doc = yaml.safe_load(share_file('config', 'frames.yaml').read_text())
    doc['frames'].append({'name': 'imu_odd', 'parent': 'frd',
                          'rotation': {'quaternion': wxyz(R_BODY_IMU).tolist()}})
    path = tmp_path_factory.mktemp('frames') / 'frames.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def test_the_exact_attitude_gives_the_known_acceleration_in_both_frames():
    stamps, _, f_s, Rt, a_ned = truth(4.0)
    R_ned_s = Rt * R_BODY_IMU
    a_s, a_enu = R_ned_s.inv().apply(a_ned), R_ENU_NED.apply(a_ned)
    assert np.abs(a_ned).max() > 0.5                          # a real acceleration, not rest
    q, qm, q_enu_s = wxyz(Rt), np.tile(wxyz(R_BODY_IMU), (len(stamps), 1)), wxyz(R_ENU_NED * R_ned_s)
    got = np.array([LinearAccel.sensor(tuple(q[k]), tuple(qm[k]), tuple(f_s[k])) for k in range(len(q))])
    assert np.abs(got - a_s).max() < 1e-9
    world = np.array([LinearAccel.world(tuple(q_enu_s[k]), tuple(got[k])) for k in range(len(q))])
    assert np.abs(world - a_enu).max() < 1e-9
    # the array form: the same numbers, and the same rows finite
    rows, ok = LinearAccel.rows(q, qm, f_s)
    np.testing.assert_array_equal(rows, got)
    assert ok.all()
    np.testing.assert_array_equal(LinearAccel.world_rows(q_enu_s, rows), world)
    # at rest, level or not, it is zero; a non-finite specific force gives nothing
    for r in (Rotation.identity(), R0):
        f_rest = (r * R_BODY_IMU).inv().apply([0.0, 0.0, -G])
        assert np.abs(LinearAccel.sensor(tuple(wxyz(r)), tuple(qm[0]), tuple(f_rest))).max() < 1e-12
    assert LinearAccel.sensor(tuple(q[0]), tuple(qm[0]), (math.nan, 0.0, -G)) is None
    assert LinearAccel.sensor(tuple(q[0]), tuple(qm[0]), (math.inf, 0.0, -G)) is None
    f_bad = f_s[:3].copy()
    f_bad[1, 2] = math.nan
    assert LinearAccel.rows(q[:3], qm[:3], f_bad)[1].tolist() == [True, False, True]


def _arrays(stamps, gyro, f, frame='imu_odd'):
    n = len(stamps)
    return bagio.ImuArrays(stamps, gyro, f, np.ones(n, dtype=bool), np.full(n, frame, dtype=object))


@pytest.mark.parametrize('online_bias', [True, False], ids=['online_bias', 'fixed_bias'])
def test_with_the_filters_attitude_the_error_is_what_the_inclination_error_implies(frames, online_bias):
    stamps, gyro, f_s, Rt, a_ned = truth()
    f_s[NAN_AT] = math.nan
    res = run(_arrays(stamps, gyro, f_s), {'correction': 'gravity', 'online_bias': online_bias}, frames)
    out = res.outputs()
    i = out.index
    assert len(i) == len(stamps) and out.lin_ok.tolist() == (i != NAN_AT).tolist()
    assert res.counts['accel_missing'] == 1
    k = out.lin_ok
    i = i[k]
    R_est, R_true = Rotation.from_quat(out.q[k][:, [1, 2, 3, 0]]), Rt[i]
    a_true = (R_true * R_BODY_IMU).inv().apply(a_ned[i])
    err = np.linalg.norm(out.lin_acc[k] - a_true, axis=1)
    incl = np.radians(incl_head_deg(R_est, R_true)[0])
    # in the sensor's frame only the inclination error counts: |R_est^T g - R^T g| = 2 |g| sin(incl/2)
    assert np.abs(err - 2.0 * G * np.sin(incl / 2.0)).max() < 1e-7
    assert np.all(err <= G * incl + 1e-9)
    # in the world frame the whole attitude error turns the specific force: at most angle * |f|
    tot = (R_est * R_true.inv()).magnitude()
    a_enu = R_ENU_NED.apply(a_ned[i])
    err_w = np.linalg.norm(out.lin_acc_world[k] - a_enu, axis=1)
    assert np.all(err_w <= tot * np.linalg.norm(f_s[i], axis=1) + 1e-9)
    # and once levelled the output is the acceleration (the specific force is ~g off). With the
    # online bias this motion lets the filter's inclination wander by degrees (its bias filter
    # takes some of the acceleration): the bound above still holds, the figure is the filter's
    late = (stamps[i] - stamps[0]) > 5e9
    if not online_bias:
        assert np.degrees(incl[late]).max() < 0.25
        assert err[late].max() < 0.1 * np.abs(a_ned).max(), err[late].max()


def _send(c, stamps, gyro, f_s, **kw):
    """The samples to the node through client ``c``, 4 ms apart."""
    for k in range(len(stamps)):
        c.send(int(stamps[k]), gyro[k], accel=tuple(float(x) for x in f_s[k]), **kw)
        c.spin(0.004)


@pytest.mark.parametrize('topics', [('/imu/linear_acceleration', '/imu/linear_acceleration_world'),
                                    ('/imu/linear_acceleration_world',)], ids=['both', 'world_only'])
def test_the_node_publishes_the_topics_as_the_array_form_over_dds(ros_node, frames, topics):
    # the node builds a topic only while it has a subscription: the world topic alone still
    # needs the sensor-frame vector it is rotated from
    from geometry_msgs.msg import AccelStamped
    stamps, gyro, f_s, _, _ = truth(5.0)
    f_s[NAN_AT] = math.nan
    got = {t: [] for t in topics}
    subs = [ros_node.create_subscription(AccelStamped, t, got[t].append, 5000) for t in got]
    n = Running(ros_node, '-p', 'correction:=gravity', '-p', f'frames_file:={frames}')
    try:
        c = n.c
        assert c.spin(20.0, lambda: all(s.get_publisher_count() > 0 for s in subs))
        _send(c, stamps, gyro, f_s, frame='imu_odd')
        want = len(stamps) - 1
        assert c.spin(20.0, lambda: len(c.pose) >= len(stamps) and all(len(v) >= want for v in got.values()))
        c.spin(0.5)                                 # nothing more comes
    finally:
        n.close()
        for s in subs:
            ros_node.destroy_subscription(s)
    res = run(_arrays(stamps, gyro, f_s), {'correction': 'gravity'}, frames)
    out = res.outputs()
    k = out.lin_ok
    assert not k.all() and len(out.stamps) == len(stamps)
    for topic, frame, want in (('/imu/linear_acceleration', 'imu_odd', out.lin_acc[k]),
                               ('/imu/linear_acceleration_world', 'enu', out.lin_acc_world[k])):
        if topic not in got:
            continue
        msgs = got[topic]
        assert [stamp_ns(m.header) for m in msgs] == out.stamps[k].tolist(), topic
        assert {m.header.frame_id for m in msgs} == {frame}, topic
        v = np.array([(m.accel.linear.x, m.accel.linear.y, m.accel.linear.z) for m in msgs])
        assert np.abs(v - want).max() < 1e-9, topic
        assert all((m.accel.angular.x, m.accel.angular.y, m.accel.angular.z) == (0.0, 0.0, 0.0) for m in msgs)


def test_a_transient_local_topic_is_sent_with_no_subscriber(ros_node, tmp_path):
    # built only for a subscriber, except where the durability is overridden to transient_local:
    # a late subscriber then gets the history of the samples sent before it came
    from geometry_msgs.msg import AccelStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    f = tmp_path / 'qos.yaml'
    f.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'correction': 'gravity', 'qos_overrides': {
        '/imu/linear_acceleration_world': {'publisher': {'durability': 'transient_local', 'depth': 20}}}}}}))
    n = Running(ros_node, '--params-file', str(f))
    late, subs = [], []
    try:
        c = n.c
        stamps, gyro, f_s, _, _ = truth(1.0)
        _send(c, stamps, gyro, f_s)
        assert c.spin(10.0, lambda: len(c.pose) >= len(stamps))
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        subs += [ros_node.create_subscription(AccelStamped, t, late.append, qos)
                 for t in ('/imu/linear_acceleration_world', '/imu/linear_acceleration')]
        assert c.spin(10.0, lambda: len(late) >= 20)
        c.spin(0.5)
        # the world topic's last 20 samples; the volatile sensor-frame one sent nothing before
        assert [stamp_ns(m.header) for m in late] == stamps[-20:].tolist()
        assert {m.header.frame_id for m in late} == {'enu'}
    finally:
        n.close()
        for s in subs:
            ros_node.destroy_subscription(s)


def test_correction_none_publishes_neither_topic(ros_node):
    from geometry_msgs.msg import AccelStamped
    got = []
    subs = [ros_node.create_subscription(AccelStamped, t, got.append, 100)
            for t in ('/imu/linear_acceleration', '/imu/linear_acceleration_world')]
    n = Running(ros_node)
    try:
        c = n.c
        stamps, gyro, f_s, _, _ = truth(0.5)
        _send(c, stamps, gyro, f_s)
        assert c.spin(10.0, lambda: len(c.pose) >= len(stamps))
        c.spin(0.5)
        assert got == []
        for t in ('/imu/linear_acceleration', '/imu/linear_acceleration_world'):
            assert ros_node.get_publishers_info_by_topic(t) == [], t
    finally:
        n.close()
        for s in subs:
            ros_node.destroy_subscription(s)


def _bag(path, stamps, gyro, f, frame='imu_odd'):
    from rosbags.rosbag2 import StoragePlugin, Writer
    d = np.zeros((len(stamps), 37))
    d[:, 4] = -1.0                                    # no orientation
    d[:, 13:16], d[:, 25:28] = gyro, f
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection('/imu/data_raw', bagio.IMU, typestore=bagio.typestore())
        for t, m in zip(stamps.tolist(), bagio.encode_stamped(stamps, frame, d)):
            w.write(c, t, m)
    return path


def test_the_replay_writes_both_topics_with_the_core_values(tmp_path, frames):
    stamps, gyro, f_s, Rt, a_ned = truth(6.0)
    f_s[NAN_AT] = math.nan
    bag = _bag(tmp_path / 'in', stamps, gyro, f_s)
    values = {'correction': 'gravity', 'frames_file': str(frames), 'imu_data_world_frame': 'ned'}
    topics, _ = replay(bag, params_file(tmp_path / 'p.yaml', values), tmp_path / 'out')
    with bagio.open_reader(tmp_path / 'out') as r:
        types = {c.topic: c.msgtype for c in r.connections}
    assert types['/imu/linear_acceleration'] == types['/imu/linear_acceleration_world'] == bagio.ACCEL
    res = run(_arrays(stamps, gyro, f_s), values, frames)
    out = res.outputs()
    k = out.lin_ok
    assert len(topics['/attitude/pose']) == len(out.stamps) == len(k) > k.sum()
    for topic, frame, want in (('/imu/linear_acceleration', 'imu_odd', out.lin_acc[k]),
                               ('/imu/linear_acceleration_world', 'ned', out.lin_acc_world[k])):
        dec = [cdr.decode_stamped(m, 6) for m in topics[topic]]
        assert [x[0] for x in dec] == out.stamps[k].tolist(), topic
        assert {x[1] for x in dec} == {frame}, topic
        v = np.array([x[2] for x in dec])
        np.testing.assert_array_equal(v[:, :3], want)
        assert np.all(v[:, 3:] == 0.0)
    # in ned the world output is the known acceleration, to what the attitude error allows
    i = out.index[k]
    tot = (Rotation.from_quat(out.q[k][:, [1, 2, 3, 0]]) * Rt[i].inv()).magnitude()
    err = np.linalg.norm(out.lin_acc_world[k] - a_ned[i], axis=1)
    assert np.all(err <= tot * np.linalg.norm(f_s[i], axis=1) + 1e-9)
    # correction none: neither topic in the bag
    topics, _ = replay(bag, params_file(tmp_path / 'none.yaml', {'frames_file': str(frames)}), tmp_path / 'none')
    with bagio.open_reader(tmp_path / 'none') as r:
        names = {c.topic for c in r.connections}
    assert '/attitude/pose' in names and not names & {'/imu/linear_acceleration', '/imu/linear_acceleration_world'}
