# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames_kin.cdr, the one codec of the node and the bag writer, against rosbags' own CDR
serializer (an independent implementation) for every message the package writes."""
import numpy as np
import pytest

from frames_kin import cdr
from frames_kin.tools import bagio

FRAMES = ['a', 'ab', 'abc', 'abcd', 'imu_link', 'base_link_x', 'enu', 'x' * 17]


def _types():
    ts = bagio.typestore()
    T = ts.types
    return ts, T


def _header(T, stamp, frame):
    t = T['builtin_interfaces/msg/Time'](sec=stamp // 10 ** 9, nanosec=stamp % 10 ** 9)
    return T['std_msgs/msg/Header'](stamp=t, frame_id=frame)


@pytest.mark.parametrize('frame', FRAMES)
def test_stamped_messages_as_rosbags_writes_them(frame):
    ts, T = _types()
    rng = np.random.default_rng(len(frame))
    stamp = 1_700_000_000_123_456_789
    v = rng.normal(size=7)
    V3, Q = T['geometry_msgs/msg/Vector3'], T['geometry_msgs/msg/Quaternion']
    pose = T['geometry_msgs/msg/PoseStamped'](_header(T, stamp, frame), T['geometry_msgs/msg/Pose'](
        T['geometry_msgs/msg/Point'](*v[:3]), Q(*v[3:])))
    want = bytes(ts.serialize_cdr(pose, 'geometry_msgs/msg/PoseStamped'))
    assert cdr.StampedEncoder(frame, 7).encode(stamp, v.tolist()) == want
    assert bagio.encode_stamped(np.array([stamp]), frame, v[None, :])[0] == want
    got = cdr.decode_stamped(want, 7)
    assert got[0] == stamp and got[1] == frame and np.array_equal(got[2], v)
    v3 = T['geometry_msgs/msg/Vector3Stamped'](_header(T, stamp, frame), V3(*v[:3]))
    assert cdr.StampedEncoder(frame, 3).encode(stamp, v[:3].tolist()) == bytes(
        ts.serialize_cdr(v3, 'geometry_msgs/msg/Vector3Stamped'))
    # a MagneticField as rosbags writes it reads back (the node's imu/mag decoder)
    cov = rng.normal(size=9)
    mag = T['sensor_msgs/msg/MagneticField'](_header(T, stamp, frame), V3(*v[:3]), cov)
    got = cdr.decode_stamped(bytes(ts.serialize_cdr(mag, 'sensor_msgs/msg/MagneticField')), cdr.MAG_DOUBLES)
    assert got[0] == stamp and got[1] == frame and np.array_equal(got[2], np.concatenate((v[:3], cov)))


@pytest.mark.parametrize('parent,child', [('enu', 'flu'), ('a', 'abcd'), ('base_link', 'imu_link'), ('x' * 9, 'y')])
def test_tf_messages_as_rosbags_writes_them(parent, child):
    ts, T = _types()
    rng = np.random.default_rng(len(parent) + 7 * len(child))
    items = []
    for k in range(3):
        q = rng.normal(size=4)
        items.append((1_700_000_000_000_000_000 + 12345 * k, parent if k != 1 else child, child if k != 1 else 'zz',
                      tuple(rng.normal(size=3)), tuple(q / np.linalg.norm(q))))
    V3, Q, Tr = (T[f'geometry_msgs/msg/{n}'] for n in ('Vector3', 'Quaternion', 'Transform'))
    msg = T['tf2_msgs/msg/TFMessage'](transforms=[T['geometry_msgs/msg/TransformStamped'](
        _header(T, s, a), b, Tr(V3(*p), Q(q[1], q[2], q[3], q[0]))) for s, a, b, p, q in items])
    assert cdr.encode_tf(items) == bytes(ts.serialize_cdr(msg, bagio.TF))
    one = T['tf2_msgs/msg/TFMessage'](transforms=msg.transforms[:1])
    s, a, b, p, q = items[0]
    assert cdr.TfEncoder(a, b).encode(s, p, q) == bytes(ts.serialize_cdr(one, bagio.TF)) == cdr.encode_tf(items[:1])
    # and read back (FrameListener follows /tf with it): rosbags' bytes give the same values
    raw = bytes(ts.serialize_cdr(msg, bagio.TF))
    assert cdr.decode_tf(raw) == [(s, a, b, tuple(p), tuple(q)) for s, a, b, p, q in items]
    assert cdr.decode_tf(bytes(ts.serialize_cdr(T['tf2_msgs/msg/TFMessage'](transforms=[]), bagio.TF))) == []
    assert cdr.decode_tf(raw[:-1]) is None and cdr.decode_tf(raw + b'\x00' * 8) is None


def test_imu_under_another_frame_keeps_every_other_value():
    ts, T = _types()
    rng = np.random.default_rng(3)
    d = rng.normal(size=37)
    raw = bagio.encode_stamped(np.array([5_000_000_001]), 'imu_link', d[None, :])[0]
    view = cdr.decode_imu(raw)[0]
    out = cdr.imu_in_frame(view, cdr.StampedEncoder('imu_frd', 37), (0.1, 0.2, 0.3, 0.9), tuple(range(9)))
    m = ts.deserialize_cdr(out, bagio.IMU)
    assert m.header.frame_id == 'imu_frd' and m.header.stamp.sec == 5 and m.header.stamp.nanosec == 1
    assert tuple(m.orientation_covariance) == tuple(float(x) for x in range(9))
    assert np.array_equal(m.linear_acceleration_covariance, d[28:37])
    assert (m.angular_velocity.x, m.linear_acceleration.z) == (d[13], d[27])
