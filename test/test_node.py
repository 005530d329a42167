# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node as its own process over real DDS (loopback): outputs against the core run
offline on the same samples, services, bad input, parameters, shutdown, bad config."""
import math
import signal
import time

import numpy as np
import pytest

from conftest import REPO, require_ros
from frames_kin.core import quaternion as Q
from frames_kin.core.frames_config import load_frames
from frames_kin.core.integrator import AttitudeIntegrator, IntegratorConfig
from motions import coning
from rosproc import NodeProcess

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


class Client:
    """Test-side publisher, subscribers and service clients."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, Vector3Stamped
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Imu
        from std_srvs.srv import Trigger

        from frames_kin_interfaces.srv import ListFrames, SetAttitude, TransformVector
        self.node = node
        self.Imu = Imu
        self.pose, self.euler, self.imu, self.enu, self.diag = [], [], [], [], []
        self.subs = [node.create_subscription(PoseStamped, 'attitude/pose', self.pose.append, 1000),
                     node.create_subscription(Vector3Stamped, 'attitude/euler', self.euler.append, 1000),
                     node.create_subscription(Imu, 'imu/data', self.imu.append, 1000),
                     node.create_subscription(PoseStamped, 'attitude/pose_enu', self.enu.append, 1000),
                     node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 100)]
        self.pub = node.create_publisher(Imu, 'imu/data_raw', qos_profile_sensor_data)
        self.tv = node.create_client(TransformVector, 'transform_vector')
        self.sa = node.create_client(SetAttitude, 'set_attitude')
        self.reset = node.create_client(Trigger, 'reset_attitude')
        self.lf = node.create_client(ListFrames, 'list_frames')
        self.TV, self.SA, self.Trigger, self.LF = TransformVector, SetAttitude, Trigger, ListFrames

    def spin(self, seconds, until=None):
        import rclpy
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(self.node, timeout_sec=0.01)
            if until is not None and until():
                return True
        return until() if until else True

    def wait_ready(self):
        ok = self.spin(20.0, lambda: self.pub.get_subscription_count() > 0 and self.tv.service_is_ready()
                       and self.lf.service_is_ready() and all(s.get_publisher_count() > 0 for s in self.subs[:3]))
        assert ok, 'attitude_node did not come up on DDS within 20 s'
        self.spin(1.5)         # discovery is per side: let the node match our endpoints too

    def send(self, stamp_ns, w, frame='imu_link', cov0=0.0, accel=(0.0, 0.0, 9.81)):
        m = self.Imu()
        m.header.frame_id = frame
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = (float(x) for x in w)
        m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = accel
        m.angular_velocity_covariance[0] = cov0
        m.orientation_covariance[0] = -1.0
        self.pub.publish(m)

    def call(self, client, req, timeout=10.0):
        import rclpy
        fut = client.call_async(req)
        rclpy.spin_until_future_complete(self.node, fut, timeout_sec=timeout)
        assert fut.done(), 'service call timed out'
        return fut.result()


@pytest.fixture
def node(ros):
    proc = NodeProcess('-p', 'integrator:=magnus4', '-p', 'diagnostics_period:=0.2')
    c = Client(ros)
    try:
        c.wait_ready()
        yield proc, c
    finally:
        dt, rc, out, err = proc.stop()
        for s in c.subs:
            ros.destroy_subscription(s)
        ros.destroy_publisher(c.pub)
        for cl in (c.tv, c.sa, c.reset, c.lf):
            ros.destroy_client(cl)
        assert 'Traceback' not in err, err


def stream(n=300, hz=200.0):
    t = np.arange(n) / hz
    _, w = coning(t, om=2 * math.pi * 0.5, beta=math.radians(20))
    return [(T0 + int(round(x * 1e9)), tuple(r)) for x, r in zip(t, w)]


def send_stream(c, samples, frame='imu_link'):
    n0 = len(c.pose)
    for s, w in samples:
        c.send(s, w, frame)
        c.spin(0.01)
    c.spin(3.0, lambda: len(c.pose) >= n0 + len(samples))


def offline(samples, frame='imu_link', integrator='magnus4'):
    tree = load_frames(REPO / 'config' / 'frames.yaml')
    mount = tree.lookup('frd', frame)
    it = AttitudeIntegrator(IntegratorConfig(integrator=integrator))
    out = []
    for s, w in samples:
        it.update(s, mount.vector(w), mount.vector((0.0, 0.0, 9.81)))
        out.append(it.q)
    return out, it


def test_outputs_equal_the_core_offline(node):
    _, c = node
    samples = stream()
    send_stream(c, samples)
    assert len(c.pose) == len(samples)
    ref, _ = offline(samples)
    for k, m in enumerate(c.pose):
        o = m.pose.orientation
        assert m.header.frame_id == 'ned'
        assert m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec == samples[k][0]
        assert np.abs(np.array((o.w, o.x, o.y, o.z)) - ref[k]).max() < 1e-12
    from frames_kin.core.euler import euler321_from_quaternion
    for m, p in zip(c.euler, c.pose):
        o = p.pose.orientation
        assert m.header.frame_id == 'frd'
        np.testing.assert_allclose((m.vector.x, m.vector.y, m.vector.z),
                                   euler321_from_quaternion((o.w, o.x, o.y, o.z)), atol=1e-12)
    # imu/data: the orientation of imu_link in enu (REP-145) = q_enu_ned q_frd_ned q_frd_imu
    tree = load_frames(REPO / 'config' / 'frames.yaml')
    q_ned_enu = tree.lookup('enu', 'ned').q
    q_imu_frd = tree.lookup('frd', 'imu_link').q
    for m, p in zip(c.imu, c.pose):
        o = p.pose.orientation
        want = Q.multiply(Q.multiply(q_ned_enu, (o.w, o.x, o.y, o.z)), q_imu_frd)
        got = (m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z)
        assert Q.angle_between(got, want) < 1e-12 and m.orientation_covariance[0] == pytest.approx(1e-4)
    from frames_kin.core.rosframes import q_flu_enu_from_q_frd_ned
    o, e = c.pose[-1].pose.orientation, c.enu[-1].pose.orientation
    assert Q.angle_between((e.w, e.x, e.y, e.z), q_flu_enu_from_q_frd_ned((o.w, o.x, o.y, o.z))) < 1e-12


def test_services(node):
    _, c = node
    samples = stream(60)
    send_stream(c, samples)
    ref, it = offline(samples)
    tree = load_frames(REPO / 'config' / 'frames.yaml')
    tree.set_dynamic('frd', samples[-1][0], it.q, w=it.angular_velocity)
    v, p = (0.3, -1.2, 2.0), (1.0, 0.5, -0.25)
    for kind in (0, 1, 2):
        req = c.TV.Request(source_frame='imu_link', target_frame='enu', kind=kind)
        req.vector.x, req.vector.y, req.vector.z = v
        req.point.x, req.point.y, req.point.z = p
        res = c.call(c.tv, req)
        assert res.success, res.message
        m = tree.lookup('enu', 'imu_link')
        want = (m.point(v), m.vector(v), m.velocity(v, p))[kind]
        np.testing.assert_allclose((res.vector.x, res.vector.y, res.vector.z), want, atol=1e-12)
        assert res.stamp.sec * 10 ** 9 + res.stamp.nanosec == samples[-1][0]
    for src, tgt, kind, pattern in (('nope', 'ned', 1, "'nope' does not exist"), ('', 'ned', 1, 'empty'),
                                    ('frd', 'ned', 9, 'kind 9'), ('frd', 'ned', 1, 'non-finite')):
        req = c.TV.Request(source_frame=src, target_frame=tgt, kind=kind)
        if pattern == 'non-finite':
            req.vector.x = math.nan
        res = c.call(c.tv, req)
        assert not res.success and pattern in res.message, res.message
    req = c.TV.Request(source_frame='frd', target_frame='ned', kind=1)
    req.stamp.sec = 5
    res = c.call(c.tv, req)
    assert not res.success and 'extrapolate' in res.message
    lf = c.call(c.lf, c.LF.Request())
    assert 'imu_link' in lf.frames and lf.parents[lf.frames.index('frd')] == 'ned' and 'frd:' in lf.yaml
    req = c.SA.Request(mode=1)
    req.euler_deg.x, req.euler_deg.y, req.euler_deg.z = 10.0, 20.0, 30.0
    res = c.call(c.sa, req)
    assert res.success
    from frames_kin.core.euler import quaternion_from_euler321
    want = quaternion_from_euler321(*map(math.radians, (10, 20, 30)))
    assert Q.angle_between((res.orientation.w, res.orientation.x, res.orientation.y, res.orientation.z), want) < 1e-12
    bad = c.SA.Request(mode=0)
    bad.orientation.w = 2.0
    assert not c.call(c.sa, bad).success
    assert c.call(c.reset, c.Trigger.Request()).success


def test_bad_input_counted_and_node_alive(node):
    proc, c = node
    samples = stream(40)
    send_stream(c, samples[:20])
    s = samples[19][0]
    c.send(s + 1000, (math.nan, 0.0, 0.0))
    c.spin(0.03)
    c.send(s + 2000, (0.1, 0.0, 0.0), cov0=-1.0)
    c.spin(0.03)
    c.send(0, (0.1, 0.0, 0.0))
    c.spin(0.03)
    c.send(s, (0.1, 0.0, 0.0))                 # duplicate
    c.spin(0.03)
    c.send(s - 1000, (0.1, 0.0, 0.0))          # a little backwards
    c.spin(0.03)
    c.send(s + 3000, (99.0, 0.0, 0.0))         # saturated
    c.spin(0.03)
    c.send(s + 4000, (0.1, 0.0, 0.0), frame='nowhere')
    c.spin(0.03)
    c.send(s + 5000, (0.1, 0.0, 0.0), frame='')
    c.spin(0.03)
    send_stream(c, samples[20:])

    def counts():
        if not c.diag:
            return {}
        return {kv.key: kv.value for kv in c.diag[-1].status[0].values}
    want = {'count_non_finite': '1', 'count_no_rates': '1', 'count_zero_stamp': '1',
            'count_duplicate_stamp': '1', 'count_backwards_stamp': '1', 'count_saturated': '1',
            'count_unknown_frame': '2'}
    assert c.spin(5.0, lambda: all(counts().get(k) == v for k, v in want.items())), counts()
    assert proc.proc.poll() is None
    ref, _ = offline(samples)
    o = c.pose[-1].pose.orientation
    assert len(c.pose) == 40 and np.abs(np.array((o.w, o.x, o.y, o.z)) - ref[-1]).max() < 1e-12


def test_parameters_at_runtime(node):
    _, c = node
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    cl = c.node.create_client(SetParameters, '/attitude_node/set_parameters')
    assert cl.wait_for_service(timeout_sec=10)

    def set_(name, value):
        if isinstance(value, str):
            pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        return c.call(cl, SetParameters.Request(parameters=[Parameter(name=name, value=pv)])).results[0]
    assert set_('integrator', 'exp').successful
    r = set_('integrator', 'rk45')
    assert not r.successful and 'integrator' in r.reason
    r = set_('world_frame', 'enu')
    assert not r.successful
    assert not set_('max_dt', -1.0).successful
    assert set_('max_dt', 0.25).successful
    c.node.destroy_client(cl)


def test_sigterm_exits_cleanly_within_2s(ros):
    proc = NodeProcess()
    c = Client(ros)
    c.wait_ready()
    send_stream(c, stream(20))
    dt, rc, out, err = proc.stop(signal.SIGTERM)
    assert dt < 2.0 and rc == 0 and 'Traceback' not in err, (dt, rc, err)
    proc = NodeProcess()
    time.sleep(1.0)
    dt, rc, out, err = proc.stop(signal.SIGINT)
    assert dt < 2.0 and 'Traceback' not in err, (dt, rc, err)


@pytest.mark.parametrize('args,pattern', [
    (('-p', 'integrator:=rk45'), "'integrator'"),
    (('-p', 'initial_quaternion:=[2.0, 0.0, 0.0, 0.0]'), "'initial_quaternion'"),
])
def test_bad_config_stops_at_start(ros, args, pattern):
    proc = NodeProcess(*args)
    try:
        rc = proc.proc.wait(timeout=20)
    finally:
        _, rc, out, err = proc.stop()
    assert rc != 0 and pattern in err, (rc, err)


def test_bad_frames_file_stops_at_start(ros, tmp_path):
    f = tmp_path / 'frames.yaml'
    f.write_text('frames:\n  - {name: frd, parent: ned, dynamic: true}\n  - {name: a, parent: b}\n'
                 '  - {name: b, parent: a}\n')
    proc = NodeProcess('-p', f'frames_file:={f}')
    proc.proc.wait(timeout=20)
    _, rc, out, err = proc.stop()
    assert rc != 0 and "frames[2] 'b'" in err and 'cycle' in err, err


def test_use_sim_time_and_clock_jump_back(ros):
    from rosgraph_msgs.msg import Clock
    proc = NodeProcess('-p', 'use_sim_time:=true', '-p', 'diagnostics_period:=0.2')
    c = Client(ros)
    clock = ros.create_publisher(Clock, '/clock', 10)

    def tick(ns):
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(ns, 1_000_000_000)
        clock.publish(m)
    try:
        c.wait_ready()
        samples = stream(40)
        for s, w in samples:
            tick(s)
            c.send(s, w)
            c.spin(0.01)
        assert c.spin(5.0, lambda: len(c.pose) == 40)
        # diagnostics carry the simulated time
        assert c.spin(5.0, lambda: bool(c.diag) and c.diag[-1].header.stamp.sec == samples[-1][0] // 10 ** 9)
        req = c.TV.Request(source_frame='frd', target_frame='ned', kind=1)
        assert c.call(c.tv, req).success
        # /clock jumps back 100 s (a bag loop): the node resets, the history is gone
        back = samples[-1][0] - 100 * 10 ** 9
        for k in range(10):
            tick(back + k * 10 ** 7)
            c.spin(0.05)
        res = c.call(c.tv, req)
        assert not res.success and 'no data yet' in res.message, res.message
        # and integration restarts from the initial attitude with the new stamps
        n0 = len(c.pose)
        for k, (s, w) in enumerate(samples[:5]):
            tick(back + k * 5_000_000)
            c.send(back + k * 5_000_000, w)
            c.spin(0.01)
        assert c.spin(5.0, lambda: len(c.pose) == n0 + 5)
        ref, _ = offline([(back + k * 5_000_000, w) for k, (s, w) in enumerate(samples[:5])],
                         integrator=IntegratorConfig().integrator)
        o = c.pose[-1].pose.orientation
        assert np.abs(np.array((o.w, o.x, o.y, o.z)) - ref[-1]).max() < 1e-12
    finally:
        ros.destroy_publisher(clock)
        _, rc, out, err = proc.stop()
    assert 'clock jumped back' in err and 'Traceback' not in err, err
