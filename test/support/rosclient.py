# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The test side of a running attitude_node: an IMU publisher, subscribers on every output,
service and parameter clients, and waits on events (matched endpoints, messages) not on time."""
import math
import time

import numpy as np

from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig
from frames_kin.core.frames.frames_config import load_frames
from frames_kin.core.motions import coning
from support.env import REPO
from support.rosproc import NodeProcess

T0 = 1_700_000_000_000_000_000
FRAMES = REPO / 'config' / 'frames.yaml'


def stamp_ns(header):
    """header.stamp (or a builtin_interfaces Time) as int ns."""
    t = getattr(header, 'stamp', header)
    return t.sec * 1_000_000_000 + t.nanosec


def param_value(value):
    """An rcl_interfaces ParameterValue for a Python value (ints stay integers)."""
    from rcl_interfaces.msg import ParameterType, ParameterValue
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    if isinstance(value, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    if all(isinstance(x, int) and not isinstance(x, bool) for x in value):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER_ARRAY, integer_array_value=list(value))
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[float(x) for x in value])


class Client:
    """Test-side publisher, subscribers and clients for the node ``node_name`` (namespace ``ns``)."""

    def __init__(self, node, ns='', node_name='attitude_node'):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
        from rcl_interfaces.srv import GetParameters, SetParameters
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Imu
        from std_srvs.srv import Trigger

        from frames_kin_interfaces.srv import ListFrames, SetAttitude, TransformVector
        self.node = node
        self.Imu = Imu
        p = (ns.rstrip('/') + '/') if ns else ''
        self.fqn = f'{p or "/"}{node_name}' if p else f'/{node_name}'
        self.pose, self.euler, self.imu, self.enu, self.twist, self.diag = [], [], [], [], [], []
        self.freq = []
        self.subs = [node.create_subscription(PoseStamped, p + 'attitude/pose', self.pose.append, 1000),
                     node.create_subscription(Vector3Stamped, p + 'attitude/euler', self.euler.append, 1000),
                     node.create_subscription(Imu, p + 'imu/data', self.imu.append, 1000),
                     node.create_subscription(PoseStamped, p + 'attitude/pose_enu', self.enu.append, 1000),
                     node.create_subscription(TwistStamped, p + 'attitude/twist', self.twist.append, 1000),
                     node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)]
        self.pub = node.create_publisher(Imu, p + 'imu/data_raw', qos_profile_sensor_data)
        self.tv = node.create_client(TransformVector, p + 'transform_vector')
        self.sa = node.create_client(SetAttitude, p + 'set_attitude')
        self.reset = node.create_client(Trigger, p + 'reset_attitude')
        self.lf = node.create_client(ListFrames, p + 'list_frames')
        self.sp = node.create_client(SetParameters, f'{self.fqn}/set_parameters')
        self.gp = node.create_client(GetParameters, f'{self.fqn}/get_parameters')
        self.TV, self.SA, self.Trigger, self.LF = TransformVector, SetAttitude, Trigger, ListFrames
        self.SetParameters, self.GetParameters = SetParameters, GetParameters

    def _on_diag(self, m):
        # the node names its status after its fully qualified name; a build that does not is
        # still followed (by its bare name), so the tests of the name can tell
        for st in m.status:
            if st.name.endswith(' topic status'):             # the FrequencyStatus of the IMU input
                if st.name.startswith(self.fqn + ':'):
                    self.freq.append(st)
            elif st.name.startswith(self.fqn + ':') or st.name.startswith('attitude_node:'):
                self.diag.append(st)

    def spin(self, seconds, until=None):
        """Spin up to ``seconds``; with ``until``, return as soon as it holds (its last value)."""
        import rclpy
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(self.node, timeout_sec=0.01)
            if until is not None and until():
                return True
        return until() if until else True

    def values(self):
        """Key-values of the node's latest diagnostics status ({} before any)."""
        return {kv.key: kv.value for kv in self.diag[-1].values} if self.diag else {}

    def wait_ready(self, timeout=30.0):
        """Until every endpoint is matched in both directions: ours see the node's, and the
        node's diagnostics report our IMU publisher and pose subscriber."""
        core = self.subs[:3] + self.subs[5:]          # pose, euler, imu/data, diagnostics
        ok = self.spin(timeout, lambda: self.pub.get_subscription_count() > 0 and self.tv.service_is_ready()
                       and self.lf.service_is_ready() and self.sp.service_is_ready()
                       and all(s.get_publisher_count() > 0 for s in core))
        assert ok, f'attitude_node did not come up on DDS within {timeout:g} s'
        n0 = len(self.diag)
        assert self.spin(timeout, lambda: len(self.diag) > n0), 'no diagnostics from the node'
        if 'imu_publishers' not in self.values():       # a build without these keys: settle instead
            self.spin(1.5)
            return
        ok = self.spin(timeout, lambda: int(self.values().get('imu_publishers', 0)) >= 1
                       and int(self.values().get('pose_subscribers', 0)) >= 1)
        assert ok, f'the node did not match our endpoints within {timeout:g} s: {self.values()}'

    def send(self, stamp, w, frame='imu_link', cov0=0.0, accel=(0.0, 0.0, 9.81)):
        """Publish one Imu sample (stamp int ns, rates rad/s in ``frame``)."""
        m = self.Imu()
        m.header.frame_id = frame
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp), 1_000_000_000)
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = (float(x) for x in w)
        m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = accel
        m.angular_velocity_covariance[0] = cov0
        m.orientation_covariance[0] = -1.0
        self.pub.publish(m)

    def send_stream(self, samples, frame='imu_link', timeout=10.0, expect=None, **kw):
        """Publish (stamp, w) samples and wait for their poses (``expect`` of them, default all)."""
        n0 = len(self.pose)
        for s, w in samples:
            self.send(s, w, frame, **kw)
            self.spin(0.004)
        want = len(samples) if expect is None else expect
        return self.spin(timeout, lambda: len(self.pose) >= n0 + want)

    def call(self, client, req, timeout=10.0):
        """One service call, waited on."""
        fut = client.call_async(req)
        # spun as ``spin`` spins: rclpy.spin_until_future_complete leaves a task on the
        # executor at every call and gets slower with each (docs/node.md)
        self.spin(timeout, fut.done)
        assert fut.done(), 'service call timed out'
        return fut.result()

    def set_params(self, **values):
        """SetParameters with typed values; the list of results."""
        from rcl_interfaces.msg import Parameter
        req = self.SetParameters.Request(parameters=[Parameter(name=k, value=param_value(v))
                                                     for k, v in values.items()])
        return self.call(self.sp, req).results

    def get_param(self, name):
        """The node's current value of a parameter (Python value)."""
        from rclpy.parameter import parameter_value_to_python
        res = self.call(self.gp, self.GetParameters.Request(names=[name]))
        return parameter_value_to_python(res.values[0])

    def transform(self, source, target, kind, vector=(0.0, 0.0, 0.0), point=(0.0, 0.0, 0.0), stamp=0):
        """transform_vector; the response."""
        req = self.TV.Request(source_frame=source, target_frame=target, kind=kind)
        req.vector.x, req.vector.y, req.vector.z = vector
        req.point.x, req.point.y, req.point.z = point
        req.stamp.sec, req.stamp.nanosec = divmod(int(stamp), 1_000_000_000)
        return self.call(self.tv, req)

    def destroy(self):
        """Remove every endpoint from the test node."""
        for s in self.subs:
            self.node.destroy_subscription(s)
        self.node.destroy_publisher(self.pub)
        for cl in (self.tv, self.sa, self.reset, self.lf, self.sp, self.gp):
            self.node.destroy_client(cl)


def quat(m):
    """(w, x, y, z) of a geometry_msgs Quaternion."""
    return (m.w, m.x, m.y, m.z)


def finite(xs):
    """True if every value is finite."""
    return all(math.isfinite(x) for x in xs)


class Running:
    """A node process with a ready client; ``close()`` checks it ended cleanly."""

    def __init__(self, ros, *args, ns='', env=None, diag=0.2):
        ros_args = list(args) + ['-p', f'diagnostics_period:={diag}']
        if ns:
            ros_args += ['-r', f'__ns:={ns}']
        self.proc = NodeProcess(*ros_args, env=env)
        self.c = Client(ros, ns=ns)
        self.ros = ros
        try:
            assert self.proc.wait_up(), self.proc.err
            self.c.wait_ready()
        except BaseException:
            self.close(check=False)
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        # checked only when the test body passed: a failure's own message comes first
        self.close(check=exc_type is None)

    def close(self, check=True):
        dt, rc, out, err = self.proc.stop()
        self.c.destroy()
        if check:
            assert 'Traceback' not in err and rc == 0, err
        return err


def stream(n=300, hz=200.0, t0=T0):
    t = np.arange(n) / hz
    _, w = coning(t, om=2 * math.pi * 0.5, beta=math.radians(20))
    return [(t0 + int(round(x * 1e9)), tuple(r)) for x, r in zip(t, w)]


def offline(samples, frame='imu_link', frames=FRAMES, q0=None, **cfg):
    """The core integrator on the same samples (mounted through the same frames file)."""
    mount = load_frames(frames).lookup('frd', frame)
    it = AttitudeIntegrator(IntegratorConfig(**cfg))
    if q0 is not None:
        it.reset(q0)
    out = []
    for s, w in samples:
        it.update(s, mount.vector(w), mount.vector((0.0, 0.0, 9.81)))
        out.append((it.q_at_stamp, it.angular_velocity))
    return out, it
