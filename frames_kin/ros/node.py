# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node: the rclpy adapter over the core integrator and frame tree (no maths here).

Subscribes ``imu/data_raw``; publishes ``attitude/pose``, ``attitude/euler``, ``imu/data``,
``attitude/pose_enu`` (optional) and ``/diagnostics``; serves ``transform_vector``,
``set_attitude``, ``reset_attitude`` and ``list_frames``. See docs/node.md.
"""
import math
import sys
import threading
import time

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger

from frames_kin_interfaces.srv import ListFrames, SetAttitude, TransformVector

from .convert import ns_to_stamp, quat_from_msg, quat_to_msg, stamp_to_ns, vec_from_msg, vec_to_msg
from .params import integrator_config, PARAMETERS
from ..core.checks import QUATERNION_NORM_TOLERANCE
from ..core.errors import FramesKinError
from ..core.euler import quaternion_from_euler321
from ..core.frames_config import load_frames
from ..core.integrator import ACCEPTED_STATUSES, AttitudeIntegrator, REJECT_REASONS
from ..paths import share_file


class AttitudeNode(Node):
    """One integrator, one frame tree; IMU on the default group, services on their own."""

    def __init__(self, **kwargs):
        """Declare parameters, load the frames file, create the interfaces (raises FramesKinError)."""
        super().__init__('attitude_node', **kwargs)
        for name, (default, desc, ro, rng) in PARAMETERS.items():
            d = ParameterDescriptor(description=desc, read_only=ro)
            if rng is not None:
                d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]),
                                                             to_value=float(rng[1]))]
            self.declare_parameter(name, default, d)
        p = {n: self.get_parameter(n).value for n in PARAMETERS}
        self._p = p
        self._lock = threading.Lock()
        self.integrator = AttitudeIntegrator(integrator_config(p))
        self.tree = load_frames(p['frames_file'] or share_file('config', 'frames.yaml'), history_s=p['history_s'])
        for f in (p['world_frame'], p['body_frame']):
            if not self.tree.has_frame(f):
                raise FramesKinError(f'frame {f!r} (world_frame/body_frame) is not in the frames file')
        if self.tree.parent(p['body_frame']) != p['world_frame']:
            raise FramesKinError(f"body_frame {p['body_frame']!r} must be a dynamic child of "
                                 f"world_frame {p['world_frame']!r} in the frames file")
        self.rejected = {'unknown_frame': 0}
        self._mount = {}                  # frame id -> Motion of that frame in the body
        self._n_in = 0
        self._rate_t0, self._rate_n, self.input_rate = time.monotonic(), 0, 0.0
        self._last_rx = None
        self.add_on_set_parameters_callback(self._on_params)

        # depth 100: a subscriber may fall 0.25 s behind at 400 Hz before it loses samples
        self.pub_pose = self.create_publisher(PoseStamped, 'attitude/pose', 100)
        self.pub_euler = self.create_publisher(Vector3Stamped, 'attitude/euler', 100)
        self.pub_imu = self.create_publisher(Imu, 'imu/data', 100)
        self.pub_enu = self.create_publisher(PoseStamped, 'attitude/pose_enu', 100)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # sensor-data QoS (best effort, volatile) with a deeper queue than its 5: service calls
        # on the same executor must not push IMU samples out (measured: 5.7% lost at 400 Hz)
        imu_qos = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
                             history=HistoryPolicy.KEEP_LAST, depth=200)
        self.sub = self.create_subscription(Imu, 'imu/data_raw', self._on_imu, imu_qos)
        svc = MutuallyExclusiveCallbackGroup()
        self.create_service(TransformVector, 'transform_vector', self._srv_transform, callback_group=svc)
        self.create_service(SetAttitude, 'set_attitude', self._srv_set, callback_group=svc)
        self.create_service(Trigger, 'reset_attitude', self._srv_reset, callback_group=svc)
        self.create_service(ListFrames, 'list_frames', self._srv_list, callback_group=svc)
        self.create_timer(p['diagnostics_period'], self._diagnostics, callback_group=svc)
        # keep the handle: rcl calls back into it, and a collected handle crashes the node
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=None, min_backward=Duration(seconds=-p['time_jump_threshold']),
                          on_clock_change=True),
            post_callback=self._on_clock_jump)
        self.get_logger().info(f"attitude_node up: integrator {p['integrator']}, frames "
                               f"{', '.join(self.tree.frames())}")

    # -- parameters ---------------------------------------------------------------------

    def _on_params(self, params):
        new = dict(self._p)
        for prm in params:
            if prm.name in PARAMETERS and PARAMETERS[prm.name][2]:
                return SetParametersResult(successful=False, reason=f'{prm.name} is read-only')
            default = PARAMETERS.get(prm.name, (None,))[0]
            if default is not None and type(prm.value) is not type(default) and not (
                    isinstance(default, list) and isinstance(prm.value, (list, tuple))):
                return SetParametersResult(successful=False, reason=(
                    f'{prm.name} must be a {type(default).__name__}, got {type(prm.value).__name__}'))
            new[prm.name] = list(prm.value) if isinstance(prm.value, (list, tuple)) else prm.value
        try:
            cfg = integrator_config(new)
        except FramesKinError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        with self._lock:
            old = self.integrator
            if cfg != old.config:
                it = AttitudeIntegrator(cfg)
                it.q, it.bias, it.stamp_ns, it.counts = old.q, old.bias, old.stamp_ns, old.counts
                it.initialized = old.initialized or it.initialized
                if it.initialized:
                    it._rest = None
                self.integrator = it
            self._p = new
            self._mount.clear()
        return SetParametersResult(successful=True)

    # -- the IMU path ---------------------------------------------------------------------

    def _mount_of(self, frame_id):
        m = self._mount.get(frame_id)
        if m is None:
            m = self.tree.lookup(self._p['body_frame'], frame_id)
            self._mount[frame_id] = m
        return m

    def _on_imu(self, msg):
        self._n_in += 1
        self._rate_n += 1
        self._last_rx = time.monotonic()
        frame = self._p['imu_frame'] or msg.header.frame_id
        try:
            mount = self._mount_of(frame)
        except FramesKinError as exc:
            self.rejected['unknown_frame'] += 1
            self.get_logger().warn(f'IMU sample rejected: {exc}', throttle_duration_sec=5.0)
            return
        stamp = stamp_to_ns(msg.header.stamp)
        w = mount.vector(vec_from_msg(msg.angular_velocity))
        a = mount.vector(vec_from_msg(msg.linear_acceleration))
        with self._lock:
            status = self.integrator.update(stamp, w, a,
                                            rates_valid=msg.angular_velocity_covariance[0] != -1.0)
            if status not in ACCEPTED_STATUSES:
                return
            if status == 'time_jump_reset':
                self.tree.clear_history(self._p['body_frame'])
            q = self.integrator.q
            rpy = self.integrator.euler321
            w_body = self.integrator.angular_velocity
            try:
                self.tree.set_dynamic(self._p['body_frame'], stamp, q, w=w_body)
            except FramesKinError:
                self.tree.clear_history(self._p['body_frame'])
                self.tree.set_dynamic(self._p['body_frame'], stamp, q, w=w_body)
        self._publish(msg, stamp, q, rpy, frame)

    def _publish(self, msg, stamp, q, rpy, frame):
        p = self._p
        pose = PoseStamped()
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = p['world_frame']
        quat_to_msg(q, pose.pose.orientation)
        self.pub_pose.publish(pose)
        eul = Vector3Stamped()
        eul.header.stamp = msg.header.stamp
        eul.header.frame_id = p['body_frame']
        vec_to_msg(rpy, eul.vector)
        self.pub_euler.publish(eul)
        var = p['orientation_stddev'] ** 2
        cov = [var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, var]
        out = Imu()
        out.header = msg.header
        out.angular_velocity = msg.angular_velocity
        out.angular_velocity_covariance = msg.angular_velocity_covariance
        out.linear_acceleration = msg.linear_acceleration
        out.linear_acceleration_covariance = msg.linear_acceleration_covariance
        try:
            q_imu = self.tree.lookup(p['imu_data_world_frame'], frame, stamp).q
            quat_to_msg(q_imu, out.orientation)
            out.orientation_covariance = cov
        except FramesKinError:
            out.orientation_covariance = [-1.0] + [0.0] * 8
        self.pub_imu.publish(out)
        if p['publish_enu'] and self.tree.has_frame('enu') and self.tree.has_frame('flu'):
            try:
                enu = PoseStamped()
                enu.header.stamp = msg.header.stamp
                enu.header.frame_id = 'enu'
                quat_to_msg(self.tree.lookup('enu', 'flu', stamp).q, enu.pose.orientation)
                self.pub_enu.publish(enu)
            except FramesKinError:
                pass

    def _on_clock_jump(self, jump):
        if jump.clock_change != 0 or jump.delta.nanoseconds < 0:
            with self._lock:
                self.integrator.reset()
                self.tree.clear_history(self._p['body_frame'])
            self.get_logger().warn('clock jumped back: attitude reset to the initial attitude')

    # -- services -------------------------------------------------------------------------

    def _srv_transform(self, req, res):
        try:
            if req.kind not in (req.POINT, req.VECTOR, req.VELOCITY):
                raise ValueError(f'kind {req.kind} is not POINT (0), VECTOR (1) or VELOCITY (2)')
            vals = vec_from_msg(req.vector) + vec_from_msg(req.point)
            if not all(math.isfinite(x) for x in vals):
                raise ValueError('vector or point holds a non-finite value')
            m = self.tree.lookup(req.target_frame, req.source_frame, stamp_to_ns(req.stamp))
            v = vec_from_msg(req.vector)
            if req.kind == req.POINT:
                out = m.point(v)
            elif req.kind == req.VECTOR:
                out = m.vector(v)
            else:
                out = m.velocity(v, vec_from_msg(req.point))
            if not all(math.isfinite(x) for x in out):
                raise ValueError('the result overflowed (values too large)')
            vec_to_msg(out, res.vector)
            res.stamp = ns_to_stamp(m.stamp_ns, TimeMsg)
            res.success = True
        except (FramesKinError, ValueError, OverflowError) as exc:
            res.success = False
            res.message = f'{type(exc).__name__}: {exc}'
        return res

    def _srv_set(self, req, res):
        try:
            if req.mode == req.QUATERNION:
                q = quat_from_msg(req.orientation)
                n = math.sqrt(sum(c * c for c in q))
                if not abs(n - 1.0) <= QUATERNION_NORM_TOLERANCE:
                    raise ValueError(f'orientation norm {n:.6g} is not within {QUATERNION_NORM_TOLERANCE:g} of 1')
                q = tuple(c / n for c in q)
            elif req.mode == req.EULER_DEG:
                e = vec_from_msg(req.euler_deg)
                if not all(math.isfinite(x) for x in e):
                    raise ValueError('euler_deg holds a non-finite value')
                q = quaternion_from_euler321(*(math.radians(x) for x in e))
            else:
                raise ValueError(f'mode {req.mode} is not QUATERNION (0) or EULER_DEG (1)')
            with self._lock:
                self.integrator.set_attitude(q)
            quat_to_msg(q, res.orientation)
            res.success, res.message = True, 'attitude set'
        except ValueError as exc:
            res.success, res.message = False, str(exc)
            quat_to_msg(self.integrator.q, res.orientation)
        return res

    def _srv_reset(self, req, res):
        with self._lock:
            self.integrator.reset()
            self.tree.clear_history(self._p['body_frame'])
        res.success, res.message = True, 'attitude reset to the initial attitude'
        return res

    def _srv_list(self, req, res):
        res.frames = self.tree.frames()
        res.parents = [self.tree.parent(f) for f in res.frames]
        res.yaml = self.tree.as_yaml()
        res.tree = self.tree.text_tree()
        return res

    # -- diagnostics ----------------------------------------------------------------------

    def counts(self):
        """Accepted and rejected counts by reason (integrator and node)."""
        with self._lock:
            c = dict(self.integrator.counts)
        c.update(self.rejected)
        return c

    def _diagnostics(self):
        now = time.monotonic()
        dt = now - self._rate_t0
        self.input_rate = self._rate_n / dt if dt > 0 else 0.0
        self._rate_t0, self._rate_n = now, 0
        c = self.counts()
        rejected = sum(c[k] for k in REJECT_REASONS) + c['unknown_frame']
        st = DiagnosticStatus(name='attitude_node: attitude integrator', hardware_id='frames_kin')
        since = (now - self._last_rx) if self._last_rx is not None else float('inf')
        if self._n_in and rejected == self._n_in:
            st.level, st.message = DiagnosticStatus.ERROR, 'all IMU samples rejected'
        elif since > self._p['no_data_timeout']:
            st.level, st.message = DiagnosticStatus.WARN, 'no IMU data'
        else:
            st.level, st.message = DiagnosticStatus.OK, 'integrating'
        it = self.integrator
        vals = {'integrator': it.config.integrator, 'input_rate_hz': f'{self.input_rate:.2f}',
                'last_dt_s': f'{it.last_dt:.9f}', 'received': str(self._n_in),
                'rejected': str(rejected), 'bias_rad_s': ' '.join(f'{b:.6g}' for b in it.bias),
                'initialized': str(it.initialized),
                'time_since_last_sample_s': f'{since:.3f}' if since != float('inf') else 'never'}
        vals.update({f'count_{k}': str(v) for k, v in c.items()})
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)


def main(args=None):
    """Entry point of ``ros2 run frames_kin attitude_node``."""
    rclpy.init(args=args)
    node = None
    try:
        node = AttitudeNode()
    except FramesKinError as exc:
        print(f'attitude_node: configuration error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    # Measured here: MultiThreadedExecutor(2) dropped ~90% of a 100 Hz IMU stream as soon as a
    # service client was connected; SingleThreadedExecutor delivered 600 of 600. The service
    # callbacks take microseconds, so one thread never holds the IMU path for long.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that was publishing while SIGTERM/SIGINT shut the context down fails
        # with RCLError: that is the shutdown, not a fault. Anything else is re-raised.
        if rclpy.ok():
            raise
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
