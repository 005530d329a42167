# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""TF in and out: tf2's rules in the core (TfIngest), the built tf2_msgs type against rosbags,
and attitude_node with a robot_state_publisher stand-in in its own process (real DDS)."""
import collections
import glob
import json
import math
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from frames_kin.core.frames.frame_tree import FrameTree
from frames_kin.core.frames.tf_echo import TfEcho
from frames_kin.core.frames.tf_ingest import static_edges, TfIngest, TfRejected
from support.env import REPO, require_ros
from support.rosclient import quat, Running, stamp_ns, stream

T0 = 1_700_000_000_000_000_000
IDENT = (1.0, 0.0, 0.0, 0.0)


# -- the core rules -------------------------------------------------------------------------

def _tree():
    t = FrameTree()
    t.add_frame('frd', 'ned', dynamic=True)
    t.add_frame('flu', 'frd', (0.0, 1.0, 0.0, 0.0))
    return t


def test_ingest_takes_new_edges_and_refuses_what_tf2_refuses():
    tree = _tree()
    ing = TfIngest(tree, protected=('frd',))
    assert ing.add('flu', 'base_link', 0, (0, 0, 0), IDENT, True) == 'added'
    assert ing.add('base_link', 'cam', 0, (0.1, 0, 0), IDENT, True) == 'added'
    assert ing.add('/base_link', 'lidar', 10, (0, 0, 0), IDENT, False) == 'added'     # leading / dropped
    assert ing.add('base_link', 'lidar', 20, (0, 0, 0), IDENT, False) == 'updated'
    assert ing.add('frd', 'flu', 0, (0, 0, 0), (0.0, 1.0, 0.0, 0.0), True) == 'agrees'
    assert ing.add('base_link', 'cam', 0, (0.2, 0, 0), IDENT, True) == 'updated'      # a static edge re-sent
    np.testing.assert_allclose(tree.lookup('base_link', 'cam').p, (0.2, 0, 0))
    cases = [(('flu', 'cam', 0, (0, 0, 0), IDENT, True), 'conflicting_parent'),
             (('cam', 'flu', 0, (0, 0, 0), IDENT, True), 'conflict_with_file'),       # flu is the file's (README)
             (('base_link', 'frd', 0, (0, 0, 0), IDENT, True), 'protected'),
             (('cam', 'base_link2', 0, (0, 0, 0), IDENT, True), None),
             (('base_link2', 'flu2', 0, (0, 0, 0), IDENT, True), None),
             (('lidar', 'x', 0, (math.nan, 0, 0), IDENT, True), 'invalid'),
             (('lidar', 'x', 0, (0, 0, 0), (0, 0, 0, 0), True), 'invalid'),
             (('', 'x', 0, (0, 0, 0), IDENT, True), 'invalid'),
             (('x', 'x', 0, (0, 0, 0), IDENT, True), 'invalid'),
             (('ned', 'frd', 0, (0, 0, 0), IDENT, False), 'protected'),
             (('frd', 'flu', 0, (0, 0, 0), IDENT, True), 'conflict_with_file'),
             (('base_link', 'lidar', 15, (0, 0, 0), IDENT, False), 'old_data'),
             (('base_link', 'lidar', 30, (0, 0, 0), IDENT, True), 'conflicting_parent'),
             (('flu2', 'cam', 0, (0, 0, 0), IDENT, True), 'conflicting_parent')]
    for args, reason in cases:
        if reason is None:
            ing.add(*args)
            continue
        with pytest.raises(TfRejected) as e:
            ing.add(*args)
        assert e.value.reason == reason, (args, e.value)
    # a cycle: base_link2 -> flu2 exists; flu2 as the parent of cam's parent chain's root closes one
    with pytest.raises(TfRejected) as e:
        ing.add('flu2', 'ned', 0, (0, 0, 0), IDENT, True)
    assert e.value.reason == 'cycle'


def test_tf_edges_interpolate_like_tf2():
    tree = _tree()
    ing = TfIngest(tree, protected=('frd',))
    qa = Rotation.from_euler('z', 10, degrees=True)
    qb = Rotation.from_euler('z', 30, degrees=True)
    for s, r, p in ((1_000, qa, (0.0, 0.0, 0.0)), (2_000, qb, (1.0, 2.0, 0.0))):
        x, y, z, w = r.as_quat()
        ing.add('flu', 'lidar', s, p, (w, x, y, z), False)
    m = tree.lookup('flu', 'lidar', 1_250)
    want = Slerp([0, 1], Rotation.concatenate([qa, qb]))(0.25)
    got = Rotation.from_quat([m.q[1], m.q[2], m.q[3], m.q[0]])
    assert (got.inv() * want).magnitude() < 1e-12
    np.testing.assert_allclose(m.p, (0.25, 0.5, 0.0), atol=1e-12)


def _rot(q):
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


def _wxyz(r):
    x, y, z, w = r.as_quat()
    return (w, x, y, z)


def _one_tf_tree(edges):
    """The parent of every child in ``edges`` ((parent, child) pairs): tf2's rules hold."""
    parents = {}
    for a, b in edges:
        assert b not in parents, f'{b!r} has two parents: {parents.get(b)!r} and {a!r}'
        parents[b] = a
    for f in parents:                                  # no loop: every chain ends at a root
        seen = set()
        while f in parents:
            assert f not in seen, f'a loop through {f!r}'
            seen.add(f)
            f = parents[f]
    return parents


def test_static_edges_hang_off_the_tf_edge_with_one_parent_each():
    # A tree with rotated and translated static edges on both sides of the moving one. The
    # oracle: every frame's pose in ned composed with scipy from the definitions alone.
    rng = np.random.default_rng(16)
    spec = [('enu', 'ned'), ('map', 'enu'), ('flu', 'frd'), ('base_link', 'flu'), ('cam', 'base_link'),
            ('imu_link', 'frd'), ('arm', 'imu_link'), ('other', 'ned')]
    tree, pose = FrameTree(), {'ned': (Rotation.identity(), np.zeros(3))}
    q_frd = _wxyz(Rotation.from_rotvec([0.3, -0.2, 1.1]))
    tree.add_frame('frd', 'ned', dynamic=True)
    tree.set_dynamic('frd', 0, q_frd)
    pose['frd'] = (_rot(q_frd), np.zeros(3))
    defs = {}
    for child, parent in spec:
        r, t = Rotation.random(random_state=rng), rng.normal(size=3)
        tree.add_frame(child, parent, _wxyz(r), tuple(t))
        defs[child] = parent
        rp, tp = pose[parent]
        pose[child] = (rp * r, tp + rp.apply(t))
    world, body = {'ned', 'enu', 'map', 'other'}, {'frd', 'flu', 'base_link', 'cam', 'imu_link', 'arm'}
    for ends in [(), ('enu', 'flu'), ('enu', 'base_link'), ('map', 'cam'), ('odom', 'base_link'), ('frd', 'flu')]:
        got = static_edges(tree, *ends)
        pairs = [(a, b) for a, b, _, _ in got] + ([ends] if ends else [])
        parents = _one_tf_tree(pairs)
        assert len(got) == len(spec) - (ends == ('frd', 'flu')), (ends, got)   # frd -> flu is the /tf edge
        for side in (world, body):               # a side that holds an end hangs off tf_parent
            if side & set(ends):
                for f in side:
                    while f in parents:
                        f = parents[f]
                    assert f == ends[0], (ends, side, parents)
        if not ends:
            assert set(pairs) == {(p_, c) for c, p_ in defs.items()}
        for a, b, q, t in got:
            ra, ta = pose[a]
            rb, tb = pose[b]
            want_r, want_t = ra.inv() * rb, ra.inv().apply(tb - ta)
            assert (_rot(q).inv() * want_r).magnitude() < 1e-12, (ends, a, b)
            np.testing.assert_allclose(t, want_t, atol=1e-12)


def test_tf_echo_knows_what_was_sent_and_nothing_else():
    # the node's own output read back: the static edges as sent (the last message only) and
    # its /tf edge at the stamps it sent, bit for bit; any other value or stamp is TF input
    rng = np.random.default_rng(11)
    echo = TfEcho(keep=8)
    edges = [('enu', 'ned', _wxyz(Rotation.random(random_state=rng)), tuple(rng.normal(size=3))) for _ in range(3)]
    edges = [(a, f'{b}{k}', q, p) for k, (a, b, q, p) in enumerate(edges)]
    echo.sent_static(edges)
    for a, b, q, p in edges:
        assert echo.is_own(a, b, 0, p, q, True) and echo.is_own('/' + a, b, 123, p, q, True)
        assert not echo.is_own(a, b, 0, p, q, False)                          # not on /tf
        assert not echo.is_own(a, b, 0, p, (q[0], q[1], q[2], np.nextafter(q[3], 2.0)), True)
        assert not echo.is_own(b, a, 0, p, q, True)
    echo.sent_static(edges[:1])
    assert not echo.is_own(*edges[1][:2], 0, edges[1][3], edges[1][2], True)
    q = _wxyz(Rotation.random(random_state=rng))
    for k in range(20):
        echo.sent('enu', 'flu', T0 + k, (0.0, 0.0, float(k)), q)
    assert echo.is_own('enu', 'flu', T0 + 19, (0.0, 0.0, 19.0), q, False)
    assert not echo.is_own('enu', 'flu', T0 + 19, (0.0, 0.0, 18.0), q, False)
    assert not echo.is_own('enu', 'base_link', T0 + 19, (0.0, 0.0, 19.0), q, False)
    assert not echo.is_own('enu', 'flu', T0 + 11, (0.0, 0.0, 11.0), q, False)           # beyond keep
    assert echo.is_own('enu', 'flu', T0 + 12, (0.0, 0.0, 12.0), q, False)


# -- the type -------------------------------------------------------------------------------

def test_built_tf2_msgs_is_the_real_type():
    require_ros()
    from rclpy.serialization import serialize_message
    from rosbags.typesys import get_typestore, Stores
    from tf2_msgs.msg import TFMessage

    import tf2_msgs
    ts = get_typestore(Stores.ROS2_JAZZY)
    share = glob.glob(os.path.join(os.path.dirname(tf2_msgs.__file__), '..', '..', '..', '..', 'share',
                                   'tf2_msgs', 'msg', 'TFMessage.json'))
    if not share:                                   # an apt install: the real package, nothing built
        share = glob.glob('/opt/ros/jazzy/share/tf2_msgs/msg/TFMessage.json')
    hashes = {h['type_name']: h['hash_string'] for h in json.load(open(share[0]))['type_hashes']}
    assert hashes['tf2_msgs/msg/TFMessage'] == ts.hash_rihs01('tf2_msgs/msg/TFMessage') == \
        'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'
    from geometry_msgs.msg import TransformStamped
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = 'odom', 'base_link'
    t.header.stamp.sec, t.header.stamp.nanosec = 12, 345
    t.transform.translation.x, t.transform.rotation.w, t.transform.rotation.z = 1.5, 0.6, 0.8
    ours = bytes(serialize_message(TFMessage(transforms=[t, t])))
    R = ts.types
    rb = R['tf2_msgs/msg/TFMessage'](transforms=[R['geometry_msgs/msg/TransformStamped'](
        header=R['std_msgs/msg/Header'](stamp=R['builtin_interfaces/msg/Time'](sec=12, nanosec=345), frame_id='odom'),
        child_frame_id='base_link', transform=R['geometry_msgs/msg/Transform'](
            translation=R['geometry_msgs/msg/Vector3'](x=1.5, y=0.0, z=0.0),
            rotation=R['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.8, w=0.6)))] * 2)
    theirs = bytes(ts.serialize_cdr(rb, 'tf2_msgs/msg/TFMessage'))
    # the same layout (the padding bytes are unspecified in CDR: rclpy leaves them as they are)
    assert len(ours) == len(theirs)
    back = ts.deserialize_cdr(ours, 'tf2_msgs/msg/TFMessage')
    assert back == rb
    from rclpy.serialization import deserialize_message
    m = deserialize_message(theirs, TFMessage)
    assert m.transforms[1].child_frame_id == 'base_link' and m.transforms[1].transform.rotation.z == 0.8
    assert bytes(serialize_message(m)) == ours or len(bytes(serialize_message(m))) == len(ours)


def test_the_serialized_tf_encoder_equals_rclpy():
    # the node publishes /tf pre-serialized: rclpy decodes it to the values, at rclpy's length
    require_ros()
    from rclpy.serialization import deserialize_message, serialize_message
    from tf2_msgs.msg import TFMessage

    from frames_kin.cdr import TfEncoder
    for parent, child in (('enu', 'flu'), ('odom', 'base_link'), ('a', 'bc'), ('a_long_world_name', 'x')):
        raw = TfEncoder(parent, child).encode(1_700_000_000_123_456_789, (1.5, -2.0, 3.25), (0.6, 0.0, 0.0, 0.8))
        m = deserialize_message(raw, TFMessage)
        assert len(m.transforms) == 1
        t = m.transforms[0]
        assert (t.header.frame_id, t.child_frame_id) == (parent, child)
        assert (t.header.stamp.sec, t.header.stamp.nanosec) == (1_700_000_000, 123_456_789)
        tr, r = t.transform.translation, t.transform.rotation
        assert (tr.x, tr.y, tr.z, r.w, r.x, r.y, r.z) == (1.5, -2.0, 3.25, 0.6, 0.0, 0.0, 0.8)
        assert len(raw) == len(bytes(serialize_message(m)))


# -- the node -------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


def _publisher(seconds, bad=False):
    from support.tf_publisher import spawn
    return spawn(T0, seconds, bad)


def _camera_in_ned(q_frd_ned, kind, v, pt):
    # by hand from the published numbers: camera_link in base_link (0.6 rad about y, offset),
    # base_link = flu, flu = frd turned 180 deg about x, frd in ned = the node's attitude
    from support.tf_publisher import CAMERA
    (cp, cq) = CAMERA
    R_bc = Rotation.from_quat([cq[1], cq[2], cq[3], cq[0]])
    R_fb = Rotation.from_rotvec([math.pi, 0, 0])
    R_nf = Rotation.from_quat([q_frd_ned[1], q_frd_ned[2], q_frd_ned[3], q_frd_ned[0]])
    R = R_nf * R_fb * R_bc
    p_cam = R_nf.apply(R_fb.apply(np.array(cp)))               # camera origin in ned
    if kind == 0:
        return R.apply(v) + p_cam
    if kind == 1:
        return R.apply(v)
    # VELOCITY: the point at pt moving at v in camera_link, seen from ned: the camera turns with
    # the body at w (frd), about ned's origin (the body's): v_ned = R v + w_ned x (R pt + p_cam)
    w_ned = R_nf.apply(np.array(pt[1]))
    return R.apply(v) + np.cross(w_ned, R.apply(pt[0]) + p_cam)


def test_tf_in_from_a_publisher_that_started_first_and_one_that_came_later(ros):
    pub = _publisher(60.0)
    late = None
    try:
        n = Running(ros, '-p', 'tf_listen:=true', '-p', 'integrator:=exp')     # the publisher was first
        try:
            c = n.c
            assert c.spin(20.0, lambda: 'camera_link' in c.call(c.lf, c.LF.Request()).frames)
            samples = stream(40)
            assert c.send_stream(samples)
            s, _ = samples[-1]
            q = quat(c.pose[-1].pose.orientation)
            assert stamp_ns(c.pose[-1].header) == s
            assert c.spin(10.0, lambda: any(stamp_ns(m.header) == s for m in c.twist))   # its own topic
            tw = next(m for m in c.twist if stamp_ns(m.header) == s).twist.angular
            w_frd = (tw.x, tw.y, tw.z)
            assert np.linalg.norm(w_frd) > 0.1                         # the body turns: VELOCITY is tested
            for kind in (0, 1, 2):
                v, pt = (0.7, -1.2, 2.5), (0.4, 0.9, -0.3)
                r = c.transform('camera_link', 'ned', kind, vector=v, point=pt, stamp=s)
                assert r.success, r.message
                np.testing.assert_allclose((r.vector.x, r.vector.y, r.vector.z),
                                           _camera_in_ned(q, kind, v, (pt, w_frd)), atol=1e-9)
            # the lidar from /tf: the latest sample, and 10 ms before it (between two 50 Hz
            # samples: interpolated like tf2; a turn about one axis at a steady rate is exact)
            from support.tf_publisher import OMEGA
            assert c.spin(10.0, lambda: c.transform('lidar', 'base_link', 1, vector=(1.0, 0, 0)).success)
            latest = c.transform('lidar', 'base_link', 1, vector=(1.0, 0.0, 0.0))
            t_latest = latest.stamp.sec * 1_000_000_000 + latest.stamp.nanosec
            for stamp in (t_latest, t_latest - 10_000_000):
                r = c.transform('lidar', 'base_link', 1, vector=(1.0, 0.0, 0.0), stamp=stamp)
                assert r.success, r.message
                a = OMEGA * (stamp - T0) * 1e-9
                np.testing.assert_allclose((r.vector.x, r.vector.y, r.vector.z), (math.cos(a), math.sin(a), 0.0),
                                           atol=1e-9)
            # a node that starts after the publisher's only /tf_static message still gets it
            late = Running(ros, '-p', 'tf_listen:=true', ns='/late')
            assert late.c.spin(20.0, lambda: 'camera_link' in late.c.call(late.c.lf, late.c.LF.Request()).frames)
        finally:
            n.close()
    finally:
        if late is not None:
            late.close()
        pub.terminate()
        pub.wait(timeout=30)


def test_tf_out_equals_pose_enu_and_follows_the_frame_names(ros):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage
    got, static = [], []
    sub = ros.create_subscription(TFMessage, '/tf', got.append, 1000)
    sub_s = ros.create_subscription(TFMessage, '/tf_static', static.append, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    n = Running(ros, '-p', 'publish_tf:=true', '-p', 'tf_child_frame:=base_link', '-p', 'publish_tf_static:=true')
    try:
        c = n.c
        assert c.spin(20.0, lambda: sub.get_publisher_count() > 0)
        samples = stream(50)
        assert c.send_stream(samples)
        assert c.spin(10.0, lambda: sum(len(m.transforms) for m in got) >= len(samples))
        tfs = {stamp_ns(t.header): t for m in got for t in m.transforms}
        enu = {stamp_ns(m.header): m for m in c.enu}
        assert len(tfs) == len(samples) and set(tfs) == set(enu)
        for s, t in tfs.items():
            assert t.header.frame_id == 'enu' and t.child_frame_id == 'base_link'
            r = t.transform.rotation
            e = enu[s].pose.orientation
            qa, qb = np.array([r.w, r.x, r.y, r.z]), np.array([e.w, e.x, e.y, e.z])
            assert min(np.abs(qa - qb).max(), np.abs(qa + qb).max()) < 1e-12
        assert c.spin(10.0, lambda: static)
        # /tf and /tf_static together: one tree (tf2's rules), every frame below enu, and the
        # chain it gives for frd in ned is the node's own attitude/pose at each stamp
        edges = {(t.header.frame_id, t.child_frame_id): t for t in static[-1].transforms}
        parents = _one_tf_tree(list(edges) + [('enu', 'base_link')])
        assert set(parents) == {'ned', 'frd', 'flu', 'base_link', 'imu_link', 'imu_frd'}, parents
        assert all(parents[f] in parents or parents[f] == 'enu' for f in parents)

        fixed = {f: _rot(quat(edges[(parents[f], f)].transform.rotation)) for f in parents if f != 'base_link'}
        for m in c.pose:
            s = stamp_ns(m.header)
            chain = {**fixed, 'base_link': _rot(quat(tfs[s].transform.rotation))}

            def in_enu(f):
                return Rotation.identity() if f == 'enu' else in_enu(parents[f]) * chain[f]
            want = in_enu('ned') * _rot(quat(m.pose.orientation))
            assert (in_enu('frd').inv() * want).magnitude() < 1e-9, s
    finally:
        n.close()
        ros.destroy_subscription(sub)
        ros.destroy_subscription(sub_s)


def test_bad_tf_is_rejected_counted_and_the_node_goes_on(ros):
    from support.tf_publisher import BAD
    n = Running(ros, '-p', 'tf_listen:=true')
    try:
        c = n.c
        pub = _publisher(3.0, bad=True)
        try:
            assert c.spin(30.0, lambda: int(c.values().get('count_tf_received', 0)) >= 10_000 + len(BAD) + 2)
        finally:
            pub.wait(timeout=60)
        want = collections.Counter(r for _, _, r in BAD)
        assert c.spin(10.0, lambda: all(int(c.values().get(f'count_tf_{r}', 0)) >= k for r, k in want.items())), \
            repr({k: v for k, v in c.values().items() if k.startswith('count_tf')})
        v = c.values()
        assert {r: int(v[f'count_tf_{r}']) for r in want} == dict(want), v
        # one WARN for the message, naming each refused edge with its reason (not one per reason)
        m = n.proc.wait_for(r'TF: \d+ edge\(s\) refused in one message: .*', 10.0)
        assert m, n.proc.err[-3000:]
        line = m.group(0)
        refused = [b for b in BAD if b[2] != 'other_parent']
        assert line.startswith(f'TF: {len(refused)} edge(s) refused'), line
        for parent, child, reason in refused:
            assert f'tf_{reason}: TF edge {parent!r} -> {child!r}' in line, (parent, child, reason, line)
        frames = c.call(c.lf, c.LF.Request(), timeout=60.0).frames     # 10 000 frames' YAML: seconds
        assert 'flood_9999' in frames and 'cam2' not in frames and 'cam3' not in frames
        # this node was running before the publisher started: its static frames came in too
        from support.tf_publisher import CAMERA
        r = c.transform('camera_link', 'base_link', 0, vector=(1.0, 0.0, 0.0))
        cq = CAMERA[1]
        want = Rotation.from_quat([cq[1], cq[2], cq[3], cq[0]]).apply([1.0, 0, 0]) + CAMERA[0]
        assert r.success and np.allclose((r.vector.x, r.vector.y, r.vector.z), want, atol=1e-12), r
        # still integrating and answering
        samples = stream(20, t0=T0 + 10_000_000_000)
        assert c.send_stream(samples)
        r = c.transform('flood_9999', 'camera_link', 0, vector=(0.0, 0.0, 0.0))
        assert r.success and r.vector.z == pytest.approx(9999.0)
    finally:
        n.close()


def test_own_tf_output_read_back_is_not_tf_input(ros):
    # The README's robot configuration with no other TF source: the node hears its own
    # /tf_static (enu -> ned, base_link -> flu, flu -> frd, ...) and /tf. Found in use: counted
    # and warned as tf_cycle, tf_conflicting_parent and tf_protected. A foreign edge that
    # disagrees is still refused.
    from geometry_msgs.msg import TransformStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage

    from frames_kin.core.frames.frames_config import load_frames
    from support.rosclient import FRAMES
    n_static = len(static_edges(load_frames(FRAMES), 'enu', 'base_link'))
    # tf_yield_timeout 0: no start hold (test_robot_tf.py has it), every sample's /tf goes out
    n = Running(ros, '-p', 'tf_listen:=true', '-p', 'publish_tf:=true', '-p', 'publish_tf_static:=true',
                '-p', 'tf_parent_frame:=enu', '-p', 'tf_child_frame:=base_link', '-p', 'tf_yield_timeout:=0.0')
    pub = None
    try:
        c = n.c
        before = c.call(c.lf, c.LF.Request())
        samples = stream(60)
        assert c.send_stream(samples)
        # every sample's /tf and the whole /tf_static came back ...
        assert c.spin(20.0, lambda: int(c.values().get('count_tf_received', 0)) >= n_static + len(samples)), \
            c.values()
        v = c.values()
        assert int(v['count_tf_published']) == len(samples), v
        assert {k: v[k] for k in v if k.startswith('count_tf_') and k not in
                ('count_tf_received', 'count_tf_published', 'count_tf_own')} == \
            {f'count_tf_{r}': '0' for r in ('invalid', 'conflicting_parent', 'cycle', 'conflict_with_file', 'protected',
                                            'old_data', 'unpublished', 'other_parent', 'held', 'static_left_out')}, v
        assert v['count_tf_own'] == v['count_tf_received'], v          # ... and were known as our own
        after = c.call(c.lf, c.LF.Request())
        assert (list(after.frames), list(after.parents)) == (list(before.frames), list(before.parents))
        assert 'refused' not in n.proc.err and c.diag[-1].level == b'\x00', (c.diag[-1].message, n.proc.err[-2000:])
        # another publisher's enu -> ned, turned by 10 deg: not ours, so tf2's rules refuse it
        pub = ros.create_publisher(TFMessage, '/tf_static', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = 'enu', 'ned'
        r_enu_ned = Rotation.from_quat([math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0])       # (x, y, z, w)
        x, y, z, w = (Rotation.from_euler('z', 10, degrees=True) * r_enu_ned).as_quat()
        t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = x, y, z, w
        pub.publish(TFMessage(transforms=[t]))
        assert c.spin(20.0, lambda: int(c.values().get('count_tf_cycle', 0)) == 1), c.values()
        assert n.proc.wait_for(r"tf_cycle: TF edge 'enu' -> 'ned'", 10.0), n.proc.err[-2000:]
    finally:
        if pub is not None:
            ros.destroy_publisher(pub)
        n.close()


def test_tf_parent_frame_not_on_tf_yet_warns_then_publishes(ros):
    # tf_parent_frame odom before anything has put odom on TF: nothing can go out on /tf; the
    # status WARNs naming it and the log says so (found in use: status OK, silence). Once odom
    # comes on /tf_static, /tf goes out: odom -> flu composed by hand with scipy.
    from geometry_msgs.msg import TransformStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage
    got = []
    sub = ros.create_subscription(TFMessage, '/tf', got.append, 1000)
    n = Running(ros, '-p', 'tf_listen:=true', '-p', 'publish_tf:=true', '-p', 'tf_parent_frame:=odom',
                '-p', 'tf_yield_timeout:=0.0')
    pub = None
    try:
        c = n.c
        samples = stream(40)
        assert c.send_stream(samples)
        assert c.spin(10.0, lambda: int(c.values().get('count_tf_unpublished', 0)) == len(samples)), c.values()
        k0 = len(c.diag)
        assert c.spin(10.0, lambda: len(c.diag) > k0)
        st = c.diag[-1]
        assert st.level == b'\x01' and "/tf not published: tf_parent_frame 'odom' is not in the frame tree" \
            in st.message, (st.level, st.message)
        assert c.values()['count_tf_published'] == '0'
        assert n.proc.wait_for(r"TF tf_unpublished: .*tf_parent_frame 'odom'", 10.0), n.proc.err[-2000:]
        # odom in ned: 30 deg about down, 1 m north, 2 m east (a localiser's static map frame)
        r_ned_odom, p_ned_odom = Rotation.from_euler('z', 30, degrees=True), np.array([1.0, 2.0, 0.0])
        pub = ros.create_publisher(TFMessage, '/tf_static', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = 'ned', 'odom'
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = p_ned_odom
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = r_ned_odom.as_quat()
        pub.publish(TFMessage(transforms=[t]))
        assert c.spin(20.0, lambda: 'odom' in c.call(c.lf, c.LF.Request()).frames)
        more = stream(30, t0=samples[-1][0] + 5_000_000)
        assert c.send_stream(more)
        assert c.spin(10.0, lambda: sum(len(m.transforms) for m in got) >= len(more))
        k0 = len(c.diag)
        assert c.spin(10.0, lambda: len(c.diag) > k0)
        assert c.diag[-1].level == b'\x00' and '/tf' not in c.diag[-1].message, c.diag[-1].message
        assert c.values()['count_tf_published'] == str(len(more))
        poses = {stamp_ns(m.header): quat(m.pose.orientation) for m in c.pose}
        r_frd_flu = Rotation.from_rotvec([math.pi, 0, 0])
        for tr in (t for m in got for t in m.transforms):
            assert (tr.header.frame_id, tr.child_frame_id) == ('odom', 'flu')
            want_r = r_ned_odom.inv() * _rot(poses[stamp_ns(tr.header)]) * r_frd_flu
            assert (_rot(quat(tr.transform.rotation)).inv() * want_r).magnitude() < 1e-12
            p = tr.transform.translation
            np.testing.assert_allclose((p.x, p.y, p.z), r_ned_odom.inv().apply(-p_ned_odom), atol=1e-12)
    finally:
        if pub is not None:
            ros.destroy_publisher(pub)
        ros.destroy_subscription(sub)
        n.close()


def test_replay_writes_tf_matching_pose_enu(tmp_path):
    from rosbags.highlevel import AnyReader

    from frames_kin.tools import bagio
    from frames_kin.tools.replay import main as replay
    from frames_kin.tools.simulate import main as simulate
    assert simulate(['coning', '-o', str(tmp_path / 'in'), '--duration', '2']) == 0
    params = tmp_path / 'p.yaml'
    params.write_text('/**:\n  ros__parameters:\n    publish_tf: true\n    publish_tf_static: true\n')
    assert replay([str(tmp_path / 'in'), '--params', str(params), '-o', str(tmp_path / 'out'), '--quiet']) == 0
    with AnyReader([tmp_path / 'out'], default_typestore=bagio.typestore()) as r:
        msgs = {}
        for con, _, raw in r.messages(connections=[c for c in r.connections if c.topic in
                                                   ('/tf', '/tf_static', '/attitude/pose_enu')]):
            msgs.setdefault(con.topic, []).append(r.deserialize(raw, con.msgtype))
    tfs = [t for m in msgs['/tf'] for t in m.transforms]
    assert len(tfs) == len(msgs['/attitude/pose_enu']) > 100
    for t, e in zip(tfs, msgs['/attitude/pose_enu']):
        assert stamp_ns(t.header) == stamp_ns(e.header) and t.child_frame_id == 'flu'
        qa = np.array([t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z])
        o = e.pose.orientation
        qb = np.array([o.w, o.x, o.y, o.z])
        assert min(np.abs(qa - qb).max(), np.abs(qa + qb).max()) < 1e-12
    assert len(msgs['/tf_static']) == 1
    static = [(t.header.frame_id, t.child_frame_id) for t in msgs['/tf_static'][0].transforms]
    parents = _one_tf_tree(static + [('enu', 'flu')])           # with the /tf edge, one tree
    assert set(parents) == {'ned', 'frd', 'flu', 'base_link', 'imu_link', 'imu_frd'}, parents
    assert REPO.exists()
