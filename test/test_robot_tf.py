# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""On a robot stack (issue 28, items 1 and 2): the URDF on /tf_static is the IMU's mounting, and
TF stays one tree. The core rules offline, then attitude_node with a robot_state_publisher and a
localiser stand-in in their own process (test/support/robot_tf.py) over real DDS. The oracles
are independent of the package: scipy rotations and a tf2-rule checker over what /tf and
/tf_static carry."""
import math
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.config import defaults
from frames_kin.core.frames.frames_config import load_frames
from frames_kin.core.frames.tf_ingest import for_params, protected_frames, TfRejected
from frames_kin.core.processing import arrays
from frames_kin.core.processing.mounting import Mounts
from frames_kin.core.processing.stream import Processor
from support.rosclient import FRAMES, quat, Running, stamp_ns

T0 = 1_700_000_000_000_000_000
HZ = 200.0
W_IMU = (0.3, -0.2, 0.5)                    # rad/s in imu_link: off every axis, so a wrong mounting shows
R_FRD_FLU = Rotation.from_quat([1.0, 0.0, 0.0, 0.0])     # scipy (x, y, z, w): 180 deg about x
# the URDF: imu_link at 90 deg yaw and 180 deg roll with an offset; then another mounting
MOUNT1 = (Rotation.from_euler('ZYX', [90.0, 0.0, 180.0], degrees=True), (0.10, -0.05, 0.20))
MOUNT2 = (Rotation.from_euler('ZYX', [-30.0, 45.0, 10.0], degrees=True), (0.0, 0.10, 0.05))
CAMERA = (Rotation.from_euler('ZYX', [10.0, 20.0, -5.0], degrees=True), (0.30, 0.00, 0.40))


def _wxyz(r):
    x, y, z, w = r.as_quat()
    return (w, x, y, z)


def _edge(parent, child, mount):
    return [parent, child, list(mount[1]), list(_wxyz(mount[0]))]


def _urdf(mount):
    return [_edge('base_link', 'imu_link', mount), _edge('base_link', 'camera_link', CAMERA)]


def _angle_deg(q_wxyz, r):
    w, x, y, z = q_wxyz
    return math.degrees((Rotation.from_quat([x, y, z, w]).inv() * r).magnitude())


def _params(**kw):
    p = defaults()
    p.update(tf_listen=True, **kw)
    return p


# -- the core rules -------------------------------------------------------------------------

def test_a_tf_edge_replaces_the_files_and_the_mounting_follows():
    tree = load_frames(FRAMES)
    ing = for_params(tree, _params())
    mounts = Mounts(tree, 'frd')
    assert tree.parent('imu_link') == 'frd'
    e = _urdf(MOUNT1)[0]
    assert ing.add(e[0], e[1], 0, e[2], e[3], True) == 'replaced'
    assert tree.parent('imu_link') == 'base_link' and ing.replaced['imu_link'] == 'frd'
    want = R_FRD_FLU * MOUNT1[0]                 # base_link = flu in the frames file
    assert _angle_deg(mounts.of('imu_link')[0], want) < 1e-9
    e2 = _urdf(MOUNT2)[0]                        # the URDF changes: the next lookup has it
    assert ing.add(e2[0], e2[1], 0, e2[2], e2[3], True) == 'updated'
    assert _angle_deg(mounts.of('imu_link')[0], R_FRD_FLU * MOUNT2[0]) < 1e-9
    # the body and the frames down to tf_child_frame are never TF's; a cycle is refused
    assert protected_frames(tree, _params(tf_child_frame='base_link')) == ('frd', 'flu', 'base_link')
    for parent, child, reason in (('odom', 'frd', 'protected'), ('camera', 'flu', 'protected'),
                                  ('imu_link', 'base_link', 'cycle')):
        with pytest.raises(TfRejected) as exc:
            ing.add(parent, child, 0, (0, 0, 0), (1, 0, 0, 0), True)
        assert exc.value.reason == reason, (parent, child, exc.value)
    assert ing.add('ned', 'enu', 0, (0, 0, 0), (0.0, 0.7071067811865476, 0.7071067811865476, 0.0), True) == 'agrees'


def test_the_file_wins_with_tf_overrides_file_false():
    tree = load_frames(FRAMES)
    ing = for_params(tree, _params(tf_overrides_file=False))
    e = _urdf(MOUNT1)[0]
    with pytest.raises(TfRejected) as exc:
        ing.add(e[0], e[1], 0, e[2], e[3], True)
    assert exc.value.reason == 'conflict_with_file'
    assert tree.parent('imu_link') == 'frd'


def _samples(n, k0=0):
    return [(T0 + int(round((k0 + k) * 1e9 / HZ)), W_IMU) for k in range(n)]


def test_replay_and_stream_apply_the_same_rule():
    # arrays.run(tf_static=) and Processor (the node's) on the same URDF: the same mounting,
    # the same attitudes; an IMU frame TF never gives: frame_waiting, then unknown_frame
    samples = _samples(600)
    p = _params(integrator='exp', tf_frame_wait=0.5)
    tf_static = [(a, b, tuple(pp), tuple(q)) for a, b, pp, q in _urdf(MOUNT1)]

    class Imu:                                   # 400 samples of imu_link, then 200 of a frame nobody gives
        stamps = np.array([s for s, _ in samples], dtype=np.int64)
        rates = np.array([w for _, w in samples], dtype=float)
        accel = np.tile([0.0, 0.0, 9.81], (600, 1))
        rates_valid = np.ones(600, dtype=bool)
        frame_ids = np.array(['imu_link'] * 400 + ['lidar_imu'] * 200, dtype=object)
    res = arrays.run(Imu, p, str(FRAMES), tf_static=tf_static)
    tree = load_frames(FRAMES)
    ing = for_params(tree, p)
    for a, b, pp, q in tf_static:
        ing.add(a, b, 0, pp, q, True)
    proc = Processor(p, tree)
    got = []
    for k in range(600):
        out = proc.imu(int(Imu.stamps[k]), Imu.frame_ids[k], tuple(Imu.rates[k]), (0.0, 0.0, 9.81))
        if out is not None:
            got.append(out.q)
    np.testing.assert_array_equal(np.array(got), res.q)
    assert res.counts['frame_waiting'] == proc.counts()['frame_waiting'] == 100      # 0.5 s at 200 Hz
    assert res.counts['unknown_frame'] == proc.counts()['unknown_frame'] == 100
    # publish_tf_static: the frames file's set, less the children the input's /tf_static gives
    res2 = arrays.run(Imu, dict(p, publish_tf=True, publish_tf_static=True, tf_child_frame='base_link'), str(FRAMES),
                      tf_static=tf_static)
    sent = {(a, b) for a, b, _, _ in res2.static_out}
    assert ('frd', 'imu_link') not in sent and ('base_link', 'imu_link') not in sent and ('flu', 'frd') in sent, sent
    r_truth = Rotation.from_rotvec(np.outer((Imu.stamps[399] - T0) * 1e-9, (R_FRD_FLU * MOUNT1[0]).apply(W_IMU)))
    assert _angle_deg(res.q[-1], r_truth[0]) < 1e-6


# -- over DDS -------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def ros(ros_node):
    return ros_node


@pytest.fixture
def robot():
    from support.robot_tf import spawn, stop
    p = spawn()
    try:
        yield p
    finally:
        stop(p)


def _cmd(p, **kw):
    from support.robot_tf import command
    return command(p, **kw)


class Tf2Checker:
    """tf2's rules over everything /tf and /tf_static carry, as received: one parent per frame
    (a static edge's parent holds from then on; the parents of a /tf frame may change, but the
    receive-time spans of two parents never overlap) and no cycle."""

    def __init__(self, node):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage
        self.seen = []                          # (t, static, parent, child)
        self.subs = [node.create_subscription(TFMessage, '/tf', lambda m: self._on(m, False), QoSProfile(
            reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
            history=HistoryPolicy.KEEP_LAST, depth=1000)),
            node.create_subscription(TFMessage, '/tf_static', lambda m: self._on(m, True), QoSProfile(
                reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                history=HistoryPolicy.KEEP_LAST, depth=100))]
        self.node = node

    def _on(self, msg, static):
        t = time.monotonic()
        for tr in msg.transforms:
            self.seen.append((t, static, tr.header.frame_id.lstrip('/'), tr.child_frame_id.lstrip('/')))

    def has(self, parent, child, after=0.0):
        return any(p == parent and c == child and t >= after for t, _, p, c in self.seen)

    def last(self, parent, child):
        return max((t for t, _, p, c in self.seen if p == parent and c == child), default=None)

    def violations(self, until=math.inf):
        """Every breach of the rules among the edges received before ``until``."""
        spans, out = {}, []
        for t, static, p, c in self.seen:
            if t > until:
                continue
            s = spans.setdefault(c, {}).setdefault(p, [t, math.inf if static else t])
            s[0], s[1] = min(s[0], t), (math.inf if static else max(s[1], t))
        for c, by_parent in spans.items():
            items = sorted(by_parent.items())
            for i, (p1, (a1, b1)) in enumerate(items):
                for p2, (a2, b2) in items[i + 1:]:
                    if a1 <= b2 and a2 <= b1:
                        out.append(f'{c!r} has parents {p1!r} and {p2!r} at once')
        parent = {c: max(by.items(), key=lambda kv: kv[1][1])[0] for c, by in spans.items()}
        for c in parent:
            f, path = c, [c]
            while f in parent:
                f = parent[f]
                if f in path:
                    out.append(f'cycle {path + [f]}')
                    break
                path.append(f)
        return out

    def destroy(self):
        for s in self.subs:
            self.node.destroy_subscription(s)


def _stream_until(c, cond, k0, timeout=30.0, w=W_IMU):
    """IMU samples at HZ (stamps T0 + k / HZ from ``k0``) while spinning, until ``cond()``;
    (held, the next k)."""
    t_end, k = time.monotonic() + timeout, k0
    t_next = time.monotonic()
    while time.monotonic() < t_end:
        if time.monotonic() >= t_next:
            c.send(T0 + int(round(k * 1e9 / HZ)), w)
            k += 1
            t_next += 1.0 / HZ
        c.spin(0.002)
        if cond():
            return True, k
    return cond(), k


def test_the_urdf_mounting_on_tf_static_drives_the_attitude(ros, robot):
    _cmd(robot, static=_urdf(MOUNT1))
    n = Running(ros, '-p', 'tf_listen:=true', '-p', 'integrator:=exp')
    try:
        c = n.c
        assert c.spin(20.0, lambda: c.call(c.lf, c.LF.Request()).parents[
            list(c.call(c.lf, c.LF.Request()).frames).index('imu_link')] == 'base_link')
        assert n.proc.wait_for(r"/tf_static edge 'base_link' -> 'imu_link' replaces the frames file's 'frd' -> "
                               r"'imu_link'", 5.0)
        samples = _samples(300)
        assert c.send_stream(samples)
        w_frd = (R_FRD_FLU * MOUNT1[0]).apply(W_IMU)        # the truth, through the URDF's mounting
        worst = 0.0
        for m in c.pose:
            t = (stamp_ns(m.header) - T0) * 1e-9
            worst = max(worst, _angle_deg(quat(m.pose.orientation), Rotation.from_rotvec(w_frd * t)))
        print(f'URDF mounting: worst attitude error over 300 samples {worst:.2e} deg')
        assert len(c.pose) == 300 and worst < 1e-6, worst
        # the file's own mounting (FLU axes) would be far off: the test can tell
        assert _angle_deg(quat(c.pose[-1].pose.orientation), Rotation.from_rotvec(
            (R_FRD_FLU).apply(W_IMU) * (samples[-1][0] - T0) * 1e-9)) > 10.0
        # transform_vector camera_link -> ned by hand: R_ned_frd R_frd_flu R_base_camera
        s = samples[-1][0]
        r_nf = Rotation.from_rotvec(w_frd * (s - T0) * 1e-9)
        v, pt = np.array([0.7, -1.2, 2.5]), np.array([0.4, 0.9, -0.3])
        for kind, want in ((1, r_nf.apply(R_FRD_FLU.apply(CAMERA[0].apply(v)))),
                           (0, r_nf.apply(R_FRD_FLU.apply(CAMERA[0].apply(pt) + CAMERA[1])))):
            r = c.transform('camera_link', 'ned', kind, vector=v if kind == 1 else pt, stamp=s)
            assert r.success, r.message
            np.testing.assert_allclose((r.vector.x, r.vector.y, r.vector.z), want, atol=1e-9)
        # the URDF changes while data flows: the next samples use the new mounting
        _cmd(robot, static=_urdf(MOUNT2))
        x = MOUNT2[0].apply([1.0, 0.0, 0.0])
        assert c.spin(20.0, lambda: np.allclose(
            [(r := c.transform('imu_link', 'base_link', 1, vector=(1.0, 0.0, 0.0))).vector.x, r.vector.y,
             r.vector.z], x, atol=1e-12))
        n0 = len(c.pose)
        assert c.send_stream(_samples(200, 300))
        after = c.pose[n0:]
        w2 = (R_FRD_FLU * MOUNT2[0]).apply(W_IMU)
        q_a = quat(after[0].pose.orientation)
        r_a = Rotation.from_quat([q_a[1], q_a[2], q_a[3], q_a[0]])
        worst = max(_angle_deg(quat(m.pose.orientation),
                               r_a * Rotation.from_rotvec(w2 * (stamp_ns(m.header) - stamp_ns(after[0].header)) * 1e-9))
                    for m in after)
        print(f'after the URDF changed: worst attitude error over {len(after)} samples {worst:.2e} deg')
        assert worst < 1e-6, worst
    finally:
        n.close()


def test_samples_wait_for_the_imu_frame_then_count_as_unknown(ros):
    # no URDF: imu2 joins nothing; within tf_frame_wait (stamps) frame_waiting, then unknown_frame
    n = Running(ros, '-p', 'tf_listen:=true', '-p', 'tf_frame_wait:=0.5')
    try:
        c = n.c
        for s, w in _samples(200):
            c.send(s, w, frame='imu2')
            c.spin(0.003)
        assert c.spin(20.0, lambda: int(c.values().get('count_frame_waiting', 0))
                      + int(c.values().get('count_unknown_frame', 0)) == 200), c.values()
        v = c.values()
        assert int(v['count_frame_waiting']) == 100 and int(v['count_unknown_frame']) == 100, v
        said = [st for st in c.diag if "'imu2' is not joined to body_frame 'frd'" in st.message]
        assert said and all(st.level[0] >= 1 for st in said), [st.message for st in c.diag[-3:]]
        assert any('waiting for TF (tf_frame_wait)' in st.message for st in said), [st.message for st in said]
    finally:
        n.close()


def test_a_localiser_stops_the_nodes_edge_and_tf_keeps_one_parent(ros, robot):
    check = Tf2Checker(ros)
    n = None
    try:
        _cmd(robot, static=_urdf(MOUNT1), odom=True)          # the robot's stack runs first
        assert check_spin(ros, lambda: check.has('odom', 'base_link') and check.has('base_link', 'imu_link'))
        n = Running(ros, '-p', 'tf_listen:=true', '-p', 'publish_tf:=true', '-p', 'publish_tf_static:=true',
                    '-p', 'tf_parent_frame:=enu', '-p', 'tf_child_frame:=base_link')          # tf_yield_timeout 5 s
        c = n.c
        ok, k = _stream_until(c, lambda: int(c.values().get('count_tf_held', 0)) > 200
                              and check.has('flu', 'frd') and any(
                                  "another node publishes 'odom' -> 'base_link'" in st.message for st in c.diag), 0)
        assert ok, c.values()
        assert n.proc.wait_for(r"TF: another node publishes 'odom' -> 'base_link'", 5.0)
        assert not check.has('enu', 'base_link') and not check.has('frd', 'imu_link'), (
            [x for x in check.seen if x[2:] in (('enu', 'base_link'), ('frd', 'imu_link'))][:3], n.proc.err)
        assert c.spin(5.0, lambda: c.values()['count_tf_static_left_out'] == '1'), c.values()
        # the localiser goes away: the node's edge comes back after tf_yield_timeout
        _cmd(robot, odom=False)
        t_off = time.monotonic()
        ok, k = _stream_until(c, lambda: check.has('enu', 'base_link'), k, timeout=30.0)
        resumed = check.last('enu', 'base_link')
        assert ok and resumed is not None
        print(f'resumed {resumed - t_off:.2f} s after the localiser stopped (tf_yield_timeout 5 s)')
        assert 4.9 < resumed - t_off < 15.0
        ok, k = _stream_until(c, lambda: check.last('enu', 'base_link') > resumed + 1.0, k)
        assert ok
        assert check.violations() == []
        # it comes back while the node publishes: the node yields within its own latency
        t_hand = time.monotonic()
        _cmd(robot, odom=True)
        ok, k = _stream_until(c, lambda: check.last('enu', 'base_link') < time.monotonic() - 1.0, k)
        assert ok
        first_odom = min(t for t, _, p, ch in check.seen if p == 'odom' and t >= t_hand)
        overlap = check.last('enu', 'base_link') - first_odom
        print(f'hand-over to a localiser that started later: both parents seen for {overlap * 1e3:.0f} ms')
        assert overlap < 1.0
        assert check.violations(until=t_hand) == []
    finally:
        if n is not None:
            n.close()
        check.destroy()


def check_spin(node, cond, timeout=20.0):
    import rclpy
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.01)
        if cond():
            return True
    return cond()
