# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""transform_vector's tuple conversions (frames_kin/ros/_srvconv.c) against the generated
converters of the message classes: in process on every kind of request, and over real DDS, a
node with them against a node without them."""
import math
import random

import pytest

from support.env import unavailable
from support.rosclient import Running, stream

T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


@pytest.fixture
def fast():
    from frames_kin.ros import srvconv
    from frames_kin_interfaces.srv import TransformVector
    if srvconv._srvconv is None:
        unavailable('frames_kin.ros._srvconv is not built (no C compiler at build time, or '
                    'FRAMES_KIN_PURE_PYTHON=1); transform_vector uses the message classes')
    f = srvconv.fast_transform_vector(TransformVector)
    assert f is not None, 'the layouts of _srvconv.c do not match TransformVector'
    return f


def requests(rng, frames, n=400):
    """TransformVector requests of every kind and outcome: known and unknown frames, every kind
    (and an invalid one), vectors and points with non-finite and huge values, stamps at, inside
    and outside the node's history."""
    from frames_kin_interfaces.srv import TransformVector
    odd = [math.nan, math.inf, -math.inf, 1e308, -0.0, 5e-324]
    stamps = [0, T0, T0 + 7_000_000, T0 + 1_234_567_891, T0 - 10_000_000_000, T0 + 100_000_000_000]
    out = []
    for k in range(n):
        r = TransformVector.Request()
        r.source_frame = rng.choice(frames + ['nope', '', 'ned/'])
        r.target_frame = rng.choice(frames + ['x' * 300])
        r.kind = rng.choice([0, 1, 2, 2, 3, 255])
        for v in (r.vector, r.point):
            v.x, v.y, v.z = (rng.choice(odd) if rng.random() < 0.05 else rng.uniform(-50, 50) for _ in range(3))
        r.stamp.sec, r.stamp.nanosec = divmod(rng.choice(stamps), 1_000_000_000)
        if rng.random() < 0.03:           # past int32 seconds once normalised (a static pair echoes it)
            r.stamp.sec, r.stamp.nanosec = 2 ** 31 - 1, 4_000_000_000
        out.append(r)
    return out


def fields(res):
    """Every field of a response, floats by their bits (-0.0 differs from 0.0)."""
    v = res.vector
    return (res.success, res.message, tuple(float.hex(x) for x in (v.x, v.y, v.z)), res.stamp.sec,
            res.stamp.nanosec)


def test_tuple_conversions_equal_the_message_classes(ros, fast):
    # the same requests through the node's two service paths; the tuple path's request and
    # response cross the compiled converters (take and send, as rclpy does them), the class
    # path's the generated ones
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Imu

    from frames_kin.ros.node import AttitudeNode
    from frames_kin_interfaces.srv import TransformVector
    n = AttitudeNode()
    try:
        for s, w in stream(300):
            m = Imu()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(s, 1_000_000_000)
            m.header.frame_id = 'imu_link'
            m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = w
            m.orientation_covariance[0] = -1.0
            n._on_raw(serialize_message(m))
        rng = random.Random(13)
        seen, refused = set(), []
        for req in requests(rng, n.tree.frames()):
            want = n._srv_transform(req, TransformVector.Response())
            taken = deserialize_message(serialize_message(req), fast.Request)
            assert taken[:3] == (req.source_frame, req.target_frame, req.kind)
            sent = n._srv_transform_tuple(taken)
            got = deserialize_message(serialize_message(sent), TransformVector.Response)
            assert fields(got) == fields(want), (req, got, want)
            seen.add((want.success, req.kind if want.success else want.message.split(':')[0]))
            if not want.success:
                refused.append(want)
        # every kind answered, and every class of refusal met
        assert {(True, 0), (True, 1), (True, 2)} <= seen, seen
        assert {(False, 'ValueError'), (False, 'FrameLookupError'), (False, 'ExtrapolationError')} <= seen, seen
        # the stamp echoed past builtin_interfaces/Time is refused alike on both paths
        assert any(not r.success and 'outside builtin_interfaces/Time' in r.message for r in refused), refused
    finally:
        n.pump.stop()                     # its services too: a server left in the graph answers no one
        n.destroy_node()


def test_the_layout_check_refuses_what_does_not_match(fast, monkeypatch):
    from std_srvs.srv import Trigger

    from frames_kin.ros import srvconv
    from frames_kin_interfaces.srv import TransformVector
    # the installed interface is the one the C layouts were written from
    assert srvconv.installed_hashes() == tuple(srvconv._srvconv.LAYOUT_HASHES)
    assert srvconv.fast_transform_vector(Trigger) is None          # another type altogether
    # converters that give the message classes back, not the tuples: refused by the comparison
    other = srvconv.FastTransformVector(TransformVector.Request, fast.Response)
    assert not srvconv._agrees(TransformVector, other)
    assert srvconv._agrees(TransformVector, fast)
    # an interface changed since (other type hashes): refused before any message is converted
    req_hash, res_hash = srvconv.installed_hashes()
    monkeypatch.setattr(srvconv, 'installed_hashes', lambda: (req_hash, 'RIHS01_' + '0' * 64))
    assert srvconv.fast_transform_vector(TransformVector) is None
    monkeypatch.setattr(srvconv, 'installed_hashes', lambda: None)
    assert srvconv.fast_transform_vector(TransformVector) is None


def answers_of_a_running_node(ros, pure):
    """60 transform_vector answers of a node (FRAMES_KIN_PURE_PYTHON=``pure``) after a stream."""
    n = Running(ros, env={'FRAMES_KIN_PURE_PYTHON': pure})
    try:
        conv = 'tuples' if pure == '0' else 'message classes'
        assert n.proc.wait_for(f'transform_vector via {conv}', 1.0), n.proc.err
        samples = stream(200)
        assert n.c.send_stream(samples)
        rng = random.Random(5)
        frames = ['imu_link', 'frd', 'ned', 'enu', 'base_link', 'nope']
        out = []
        for _ in range(60):
            kind = rng.choice([0, 1, 2])
            vec = tuple(rng.uniform(-3, 3) for _ in range(3))
            pt = tuple(rng.uniform(-3, 3) for _ in range(3))
            stamp = rng.choice([0, samples[rng.randrange(len(samples))][0], samples[-1][0] + 10_000_000_000])
            r = n.c.transform(rng.choice(frames), rng.choice(frames), kind, vec, pt, stamp)
            out.append(fields(r))
    finally:
        n.close()
    return out


def test_a_running_node_answers_alike_with_and_without_them(ros, fast):
    # over real DDS: the same stream and the same requests into a node with its compiled paths
    # (tuples, kernels) and one with none (message classes, the Python twins); the in-process
    # test above tells the conversions apart from the integrator
    fast_answers = answers_of_a_running_node(ros, '0')
    assert answers_of_a_running_node(ros, '1') == fast_answers
    assert sum(a[0] for a in fast_answers) >= 30 and not all(a[0] for a in fast_answers)
