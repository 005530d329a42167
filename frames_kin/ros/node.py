# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""attitude_node: the rclpy adapter over the core integrator and frame tree (no maths here).

Subscribes ``imu/data_raw`` (and ``imu/mag`` with ``correction: gravity_mag``); publishes
``attitude/pose``, ``attitude/euler``, ``attitude/twist``, ``imu/data``, ``attitude/pose_enu``
(optional), ``imu/linear_acceleration`` and ``imu/linear_acceleration_world`` (correction on)
and ``/diagnostics``;
serves ``transform_vector``, ``set_attitude``, ``reset_attitude`` and ``list_frames``.
Topics, parameters, QoS and the stream rules: docs/node.md.

Threads: the IMU samples and the four services go through a ``Pump`` (its own thread and wait
set, serialized messages in and out); the executor serves the parameters and the diagnostics
timer. The integrator is guarded by ``_lock``; the frame tree has its own lock.
"""
import math
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped, Vector3Stamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockChange, ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSPolicyKind, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, MagneticField
from std_srvs.srv import Trigger

from frames_kin_interfaces.srv import ListFrames, SetAttitude, TransformVector

from .client import RESPONSE_QOS
from .convert import quat_to_msg, vec_from_msg
from .health import EventLog, frequency_status, judge, Window
from .pump import Pump
from .srvconv import fast_transform_vector
from .. import cdr
from ..core.attitude.integrator import REJECT_REASONS
from ..core.config import (aiding_config, coerce, config_errors, config_warnings, describe, diagnostics_period,
                           integrator_config, new_warnings, NODE_NAME, PARAMETERS, READ_ONLY, resolved_rate_model,
                           unknown_keys_warning, validate)
from ..core.errors import ConfigError, error_code, FramesKinError
from ..core.frames.frames_config import load_frames
from ..core.geometry.euler import euler321_from_quaternion
from ..core.processing import Processor, services
from ..core.processing.imu_data import covariance, UNKNOWN
from ..core.processing.startup import check_output_frames
from ..core.processing.status import AidingStatus
from ..core.processing.stream import Sample
from ..paths import share_file


#: the QoS a user may override from the params file on every IMU input and attitude output:
#: rclpy's defaults (history, depth, reliability) and durability (docs/node.md, "QoS")
QOS_OVERRIDES = QoSOverridingOptions([*QoSOverridingOptions.with_default_policies().policy_kinds,
                                      QoSPolicyKind.DURABILITY])


class AttitudeBody:
    """The one body of ``AttitudeNode`` and ``AttitudeLifecycleNode`` (mixed into a rclpy node):
    ``_setup`` reads the parameters and the frames and creates the outputs, ``_open_input`` the
    IMU subscriptions, the services (a ``Pump``, started by the caller) and the diagnostics timer;
    ``_close_input`` and ``_release`` undo them."""

    pump = None
    proc = None

    def _setup(self):
        """Declare (once) and read the parameters, load the frames file, create the outputs
        (raises FramesKinError)."""
        p = self._declare_parameters()
        self._p = p
        self._lock = threading.Lock()
        config_errors(p)
        self.tree = load_frames(p['frames_file'] or share_file('config', 'frames.yaml'), history_s=p['history_s'])
        for w in config_warnings(p):
            self.get_logger().warn(w)
        self.rejected = {'malformed': 0, 'mag_malformed': 0}
        self._events = EventLog(lambda text: self.get_logger().warn(text))
        # every rule of the IMU path (core.processing, the replay's too); start-up checks here
        self.proc = Processor(p, self.tree, events=self._events.event, warn=self.get_logger().warn)
        self.integrator = self.proc.filter
        self._window = Window()
        self._aiding_status = AidingStatus()
        self._n_unknown = 0                # samples of an unjoined frame at the last diagnostics
        self._n_in = 0
        self._rate_t0, self._rate_n, self.input_rate = time.monotonic(), 0, 0.0
        self._last_rx = self._last_view = None
        self._clock_back = None            # [clock ns after a jump back, samples then, idle ticks]
        self._encoders()
        self.tf = None
        if p['tf_listen'] or p['publish_tf'] or p['publish_tf_static']:
            from .tf_bridge import TfBridge
            self.tf = TfBridge(self, self.tree, p, self._events)
        if not getattr(self, '_param_callbacks', False):    # once per node, over configure/cleanup cycles
            self._param_callbacks = True
            self.add_pre_set_parameters_callback(self._keep_types)
            self.add_on_set_parameters_callback(self._on_params)

        # depth 100: a subscriber may fall 0.25 s behind at 400 Hz before it loses samples;
        # reliable, volatile (rclpy's default profile): overridable (QOS_OVERRIDES)
        def out(msg_type, topic):
            return self.create_publisher(msg_type, topic, 100, qos_overriding_options=QOS_OVERRIDES)
        self.pub_pose = out(PoseStamped, 'attitude/pose')
        self.pub_euler = out(Vector3Stamped, 'attitude/euler')
        self.pub_twist = out(TwistStamped, 'attitude/twist')
        self.pub_imu = out(Imu, 'imu/data')
        self.pub_enu = out(PoseStamped, 'attitude/pose_enu')
        self.pub_lin = self.pub_lin_world = None
        if self.proc.lin_acc.on:               # correction is read-only: decided once
            self.pub_lin = out(AccelStamped, 'imu/linear_acceleration')
            self.pub_lin_world = out(AccelStamped, 'imu/linear_acceleration_world')
            # overridden to transient_local, a topic keeps a history for late subscribers: sent always
            self._lin_always = tuple(pub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                     for pub in (self.pub_lin, self.pub_lin_world))
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._fast = fast_transform_vector(TransformVector)
        # keep the handle: rcl calls back into it, and a collected handle crashes the node
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=None, min_backward=Duration(seconds=-p['time_jump_threshold']),
                          on_clock_change=True),
            post_callback=self._on_clock_jump)

    def _open_input(self):
        """The IMU subscriptions and the services on a new (not started) pump, the diagnostics timer."""
        # sensor-data QoS (REP-2003: best effort, volatile) with a deeper queue than its 5, so that
        # a burst never pushes samples out; the pump drains every ready sample per wake-up
        imu_qos = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
                             history=HistoryPolicy.KEEP_LAST, depth=200)
        # the IMU samples and the frame services share one lean thread (see pump.py): requests
        # are answered between samples, without the executor's per-wake-up Python work
        self.pump = Pump(self, on_error=self._on_pump_error)
        self._mag_rx = 0
        self._imu_index = 0
        if self.integrator.use_mag:
            # drained before the IMU in each wake-up: a field that came with an IMU sample is
            # queued before the next one is integrated (the filter's order rule, aiding.py)
            self.pump.add_subscription(MagneticField, 'imu/mag', imu_qos, self._on_mag, QOS_OVERRIDES)
            self._imu_index = 1
        self.pump.add_subscription(Imu, 'imu/data_raw', imu_qos, self._on_raw, QOS_OVERRIDES)
        self._imu_topic = self.resolve_topic_name('imu/data_raw')
        # the request and the response as tuples where the compiled srvconv passes its check;
        # the clients' history of 100 on our side too: every response goes to every client, and
        # a response writer that keeps 10 drops one a slow client has not acknowledged yet
        if self._fast is not None:
            self.pump.add_service(TransformVector, 'transform_vector', self._srv_transform_tuple,
                                  qos=RESPONSE_QOS, take_type=self._fast.Request)
        else:
            self.pump.add_service(TransformVector, 'transform_vector', self._srv_transform, qos=RESPONSE_QOS)
        self.pump.add_service(SetAttitude, 'set_attitude', self._srv_set, qos=RESPONSE_QOS)
        self.pump.add_service(Trigger, 'reset_attitude', self._srv_reset, qos=RESPONSE_QOS)
        self.pump.add_service(ListFrames, 'list_frames', self._srv_list, qos=RESPONSE_QOS)
        # wall time: with use_sim_time the status must go on when /clock stops
        self._rate_t0, self._rate_n = time.monotonic(), 0
        self._diag_timer = self.create_timer(diagnostics_period(self._p), self._diagnostics,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _close_input(self):
        """Stop the pump (its subscriptions and services go with it) and the diagnostics timer."""
        if self.pump is not None:
            self.pump.stop()
            self.pump = None
        timer, self._diag_timer = getattr(self, '_diag_timer', None), None
        if timer is not None:
            self.destroy_timer(timer)

    def _release(self):
        """Every entity and the state of ``_setup`` (the parameters stay declared)."""
        self._close_input()
        for name in ('pub_pose', 'pub_euler', 'pub_twist', 'pub_imu', 'pub_enu', 'pub_lin', 'pub_lin_world',
                     'pub_diag'):
            pub = getattr(self, name, None)
            if pub is not None:
                self.destroy_publisher(pub)
                setattr(self, name, None)
        tf, self.tf = getattr(self, 'tf', None), None
        if tf is not None:     # TfBridge's endpoints (it has no close of its own)
            for sub in getattr(tf, 'subs', None) or ():
                self.destroy_subscription(sub)
            for pub in (getattr(tf, 'pub', None), getattr(tf, 'static_pub', None)):
                if pub is not None:
                    self.destroy_publisher(pub)
        handle, self._jump_handle = getattr(self, '_jump_handle', None), None
        if handle is not None:
            handle.unregister()
        self.proc = self.integrator = self.tree = None

    def log_up(self):
        """The start-up line (tests and users wait on it): everything is serving from here."""
        p = self._p
        conv = 'tuples' if self._fast is not None else 'message classes'
        self.get_logger().info(f"attitude_node up: integrator {p['integrator']} ({resolved_rate_model(p)} "
                               f"rates), correction {p['correction']}, frames {', '.join(self.tree.frames())}, "
                               f'transform_vector via {conv}')

    # -- parameters ---------------------------------------------------------------------

    def _declare_parameters(self):
        # Numeric parameters are dynamically typed so that an integer where a float is meant
        # (-p max_rate:=35, [0, 0, 90]) is taken, as the bag tools take it; validate() (type,
        # range, choices) is the one rule for both, and the stored value is the coerced one.
        overrides = getattr(self, '_parameter_overrides', {})
        w = unknown_keys_warning([k for k in overrides if not k.startswith('qos_overrides.')
                                  and k != 'start_type_description_service'], 'parameters')
        if w:
            self.get_logger().warn(w)
        values, fix = {}, []
        for name, spec in PARAMETERS.items():
            numeric = not isinstance(spec.default, (str, bool))
            d = ParameterDescriptor(description=describe(name), read_only=spec.read_only, dynamic_typing=numeric)
            if self.has_parameter(name):            # a second configure: the values set since
                raw = self.get_parameter(name).value
            else:
                raw = self.declare_parameter(name, spec.default, d).value
            try:
                values[name] = validate(name, raw)
            except ConfigError as exc:
                raise ConfigError(f'{exc} (set with -p or a params file)') from None
            if numeric and Parameter(name, value=raw).type_ != Parameter(name, value=values[name]).type_:
                fix.append(Parameter(name, value=values[name]))
        if fix:
            self.set_parameters(fix)          # before the callback: the stored types become ours
        return values

    def _keep_types(self, params):
        # a runtime set keeps the declared type: 35 for max_rate or [0, 0, 0] for gyro_bias is
        # stored as the double (array) it is declared as, as at start-up; a value that cannot be
        # coerced is left for _on_params to refuse with its reason
        out = []
        for prm in params:
            spec = PARAMETERS.get(prm.name)
            if spec is not None and not isinstance(spec.default, (str, bool)):
                try:
                    v = coerce(prm.name, prm.value)
                    if Parameter(prm.name, value=v).type_ != prm.type_:
                        prm = Parameter(prm.name, value=v)
                except ConfigError:
                    pass
            out.append(prm)
        return out

    def _on_params(self, params):
        if self.proc is None:                  # not configured (lifecycle): each value on its own
            for prm in params:
                try:
                    if prm.name in PARAMETERS:
                        validate(prm.name, prm.value)
                except ConfigError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
            return SetParametersResult(successful=True)
        new = dict(self._p)
        for prm in params:
            if prm.name not in PARAMETERS:
                continue                       # use_sim_time and rclpy's own
            if prm.name in READ_ONLY:
                return SetParametersResult(successful=False, reason=f'{prm.name} is read-only')
            try:
                new[prm.name] = validate(prm.name, prm.value)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        try:
            integrator_config(new)
            aiding_config(new)
            config_errors(new)
            check_output_frames(self.tree, new)
        except FramesKinError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        with self._lock:
            self.proc.reconfigure(new)
            old, self._p = self._p, new
            self._encoders()
        for w in new_warnings(old, new):       # once per change, not on every later set
            self.get_logger().warn(w)
        return SetParametersResult(successful=True)

    # -- the IMU path ---------------------------------------------------------------------

    def _encoders(self):
        p = self._p
        self._enc_pose = cdr.StampedEncoder(p['world_frame'], 7)
        self._enc_euler = cdr.StampedEncoder(p['body_frame'], 3)
        self._enc_twist = cdr.StampedEncoder(p['body_frame'], 6)
        self._enc_enu = cdr.StampedEncoder('enu', 7)
        self._enc_imu = {}                 # imu/data under imu_frame, by frame id
        self._enc_lin = {}                 # imu/linear_acceleration, by frame id
        self._enc_lin_world = cdr.StampedEncoder(p['imu_data_world_frame'], 6)

    def _on_raw(self, raw):
        """One serialized Imu from the pump."""
        self._n_in += 1
        self._rate_n += 1
        self._window.received += 1
        self._last_rx = time.monotonic()
        d = cdr.decode_imu(raw)
        if d is None:
            d = self._decode_slow(raw)
            if d is None:
                return
        view, w_imu, cov0, a_imu = d
        self._last_view = view             # its frame is the hardware_id of the diagnostics
        proc = self.proc
        with self._lock:
            cb = self._clock_back
            if cb is not None and view.stamp_ns <= cb[0] + self.integrator.config.time_jump_threshold * 1e9:
                self._clock_back = None    # the new time base: the stream's own rule resets, once
            n = proc.n_accepted
            out = proc.imu(view.stamp_ns, view.frame_id, w_imu, a_imu, cov0 != -1.0)
            self._window.accepted += proc.n_accepted - n
        if out is not None:
            self._publish(out, view)

    def _on_mag(self, raw):
        """One serialized MagneticField from the pump: rotated into the body, queued by stamp."""
        self._mag_rx += 1
        d = cdr.decode_stamped(raw, cdr.MAG_DOUBLES)      # the fixed layout without a message class
        if d is not None:
            stamp, frame, v = d
            field = v[:3]
        else:
            try:
                m = deserialize_message(raw, MagneticField)
            except Exception as exc:
                self.rejected['mag_malformed'] += 1
                self._events.event('mag_malformed', f'{type(exc).__name__}: {exc}')
                return
            f, frame = m.magnetic_field, m.header.frame_id
            stamp, field = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, (f.x, f.y, f.z)
        with self._lock:
            self.proc.mag(stamp, frame, field)

    def _decode_slow(self, raw):
        # Not little-endian CDR of the fixed layout: rclpy's deserializer, same fields.
        try:
            m = deserialize_message(raw, Imu)
        except Exception as exc:
            self.rejected['malformed'] += 1
            self._events.event('malformed', f'{type(exc).__name__}: {exc}')
            return None
        from rclpy.serialization import serialize_message
        d = cdr.decode_imu(bytes(serialize_message(m)))
        if d is None:
            self.rejected['malformed'] += 1
            self._events.event('malformed')
        return d

    def _publish(self, out, view):
        """The outputs of one sample (``core.processing.stream.Sample``); ``view`` None: no
        imu/data, as after a set."""
        stamp, q, proc = out.stamp, out.q, self.proc
        self.pub_pose.publish(self._enc_pose.encode(stamp, (0.0, 0.0, 0.0, q[1], q[2], q[3], q[0])))
        self.pub_euler.publish(self._enc_euler.encode(stamp, euler321_from_quaternion(q)))
        self.pub_twist.publish(self._enc_twist.encode(stamp, (0.0, 0.0, 0.0) + tuple(out.w)))
        if view is not None:
            qw = proc.imu_data.q(q, out.q_mount, out.static, out.frame, stamp)
            if qw is None:
                qi, cov = UNKNOWN
            else:
                qi, cov = (qw[1], qw[2], qw[3], qw[0]), covariance(proc.stddev(), self._p['orientation_stddev'])
            if out.frame == view.frame_id:
                self.pub_imu.publish(cdr.imu_with_orientation(view, qi, cov))
            else:                     # imu_frame: the message says the frame its values are in
                enc = self._enc_imu.get(out.frame)
                if enc is None:
                    enc = self._enc_imu[out.frame] = cdr.StampedEncoder(out.frame, cdr.IMU_DOUBLES)
                self.pub_imu.publish(cdr.imu_in_frame(view, enc, qi, cov))
            if self.pub_lin is not None:
                self._publish_linear(out, qw)
        if self.tf is not None and self.tf.pub is not None:
            edge = proc.tf.edge(q, stamp)
            self.tf.publish(stamp, edge, None if edge is not None else proc.tf.why)
        if proc.enu.on:
            qe = proc.enu.q(q, stamp)
            if qe is not None:
                self.pub_enu.publish(self._enc_enu.encode(stamp, (0.0, 0.0, 0.0, qe[1], qe[2], qe[3], qe[0])))

    def _publish_linear(self, out, qw):
        # imu/linear_acceleration in the sample's frame, and in imu/data's world through its
        # orientation qw (w, x, y, z; None: not known); angular zero (not estimated). Built only
        # for a topic with a matched subscription (about 1 us to ask, against 10-15 us to build
        # and send both): a recorder or a controller that subscribes gets every sample from then
        # on; a topic overridden to transient_local is sent always (its history is for later ones)
        keep_s, keep_w = self._lin_always
        sensor = keep_s or self.pub_lin.get_subscription_count()
        world = keep_w or self.pub_lin_world.get_subscription_count()
        if not (sensor or world):
            return
        a = self.proc.lin_acc.sensor(out.q, out.q_mount, out.f)
        if a is None:
            return
        if sensor:
            enc = self._enc_lin.get(out.frame)
            if enc is None:
                enc = self._enc_lin[out.frame] = cdr.StampedEncoder(out.frame, 6)
            self.pub_lin.publish(enc.encode(out.stamp, a + (0.0, 0.0, 0.0)))
        if world and qw is not None:
            aw = self.proc.lin_acc.world(qw, a)
            self.pub_lin_world.publish(self._enc_lin_world.encode(out.stamp, aw + (0.0, 0.0, 0.0)))

    def _on_pump_error(self, exc):
        self.get_logger().error(f'internal error (a sample or request dropped): {type(exc).__name__}: {exc}',
                                throttle_duration_sec=5.0)

    def _on_clock_jump(self, jump):
        # use_sim_time switched at runtime changes the clock's source, not the data: the attitude
        # follows the IMU stamps (which reset it themselves if they jump back), so it is kept.
        if jump.clock_change in (ClockChange.ROS_TIME_ACTIVATED, ClockChange.ROS_TIME_DEACTIVATED):
            on = jump.clock_change == ClockChange.ROS_TIME_ACTIVATED
            self.get_logger().info(f"clock source switched to {'/clock (use_sim_time)' if on else 'system time'}: "
                                   'attitude kept (it follows the IMU stamps)')
            return
        # Not a reset yet: /clock and the IMU are separate topics, so on a bag loop the last
        # samples of the pass may come after the jump, and must keep their attitude; the first
        # sample of the new time base resets by its stamp (the stream's rule, the replay's too).
        # Only a stream that stays silent is reset by the clock (_clock_reset_if_idle).
        if jump.delta.nanoseconds < 0:
            now = self.get_clock().now().nanoseconds
            with self._lock:
                last = self.integrator.stamp_ns
                if last is None or last - now <= self.integrator.config.time_jump_threshold * 1e9:
                    return
                self._clock_back = [now, self._n_in, 0]

    def _clock_reset_if_idle(self):
        """On the diagnostics timer: the clock jumped back and no IMU sample came for a whole
        period since: reset to the initial attitude (the history is gone with the old time)."""
        if self._clock_back is None:
            return
        with self._lock:
            cb = self._clock_back
            if cb is None:
                return
            if cb[1] != self._n_in:             # samples of the old time base still coming
                cb[1], cb[2] = self._n_in, 0
                return
            cb[2] += 1
            if cb[2] < 2:                       # the first tick may follow the jump at once
                return
            self._clock_back = None
            last = self.integrator.stamp_ns
            if last is None or last - cb[0] <= self.integrator.config.time_jump_threshold * 1e9:
                return
            self.integrator.reset()
            self.tree.clear_history(self._p['body_frame'])
        self.get_logger().warn('clock jumped back: attitude reset to the initial attitude')

    # -- services -------------------------------------------------------------------------

    def _transform(self, source, target, kind, vec, pt, stamp):
        return services.transform(self.tree, source, target, kind, vec, pt, stamp)

    def _srv_transform(self, req, res):
        # the message-class path (no compiled srvconv): each field read once
        v, pt, st = req.vector, req.point, req.stamp
        try:
            out, used = self._transform(req.source_frame, req.target_frame, req.kind, (v.x, v.y, v.z),
                                        (pt.x, pt.y, pt.z) if req.kind == 2 else None,
                                        st.sec * 1_000_000_000 + st.nanosec)
            r = res.vector
            r.x, r.y, r.z = out
            res.stamp.sec, res.stamp.nanosec = divmod(used, 1_000_000_000)
            res.success = True
        except (FramesKinError, ValueError, OverflowError) as exc:
            res.success = False
            res.message = f'{type(exc).__name__}: {exc}'
            res.error_code = error_code(exc)
        return res

    def _srv_transform_tuple(self, req):
        # the srvconv path: the request as a tuple in, a tuple out (a failure as a message)
        source, target, kind, vx, vy, vz, px, py, pz, (sec, nsec) = req
        try:
            out, used = self._transform(source, target, kind, (vx, vy, vz), (px, py, pz),
                                        sec * 1_000_000_000 + nsec)
            return self._fast.Response((out[0], out[1], out[2], *divmod(used, 1_000_000_000)))
        except (FramesKinError, ValueError, OverflowError) as exc:
            return TransformVector.Response(success=False, message=f'{type(exc).__name__}: {exc}',
                                            error_code=error_code(exc))

    def _srv_set(self, req, res):
        try:
            o = req.orientation
            q = services.requested_attitude(req.mode, (o.x, o.y, o.z, o.w), vec_from_msg(req.euler_deg))
            body = self._p['body_frame']
            with self._lock:
                self.integrator.set_attitude(q)
                stamp = self.integrator.stamp_ns
                if stamp is None:
                    stamp = self.get_clock().now().nanoseconds
                q_now = self.integrator.q_at_stamp
                w_body = self.integrator.angular_velocity
                # the set is a discontinuity: no interpolation across it
                self.tree.clear_history(body)
                if stamp > 0:
                    self.proc.set_body(stamp, q_now, w_body)
            if stamp > 0:
                self._publish(Sample(stamp, q_now, w_body, None, None, False), None)
            quat_to_msg(q, res.orientation)
            res.success, res.message = True, 'attitude set'
        except ValueError as exc:
            res.success, res.message, res.error_code = False, str(exc), res.INVALID_ARGUMENT_ERROR
            quat_to_msg(self.integrator.q_at_stamp, res.orientation)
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
        """Accepted and rejected counts by reason (the processing's, the node's and TF's)."""
        with self._lock:
            c = self.proc.counts()
        c.update(self.rejected)
        if self.tf is not None:
            c.update(self.tf.counts)
        if not self.integrator.on:
            c.pop('mag_malformed', None)
        return c

    def _diagnostics(self):
        self._clock_reset_if_idle()
        now = time.monotonic()
        dt = now - self._rate_t0
        self.input_rate = self._rate_n / dt if dt > 0 else 0.0
        self._rate_t0, self._rate_n = now, 0
        c = self.counts()
        rejected = sum(c[k] for k in REJECT_REASONS) + c['unknown_frame'] + c['malformed'] + c.get('frame_waiting', 0)
        received, accepted = self._window.take()
        since = (now - self._last_rx) if self._last_rx is not None else math.inf
        it = self.integrator
        level, message = judge(received, accepted, since, self._p['no_data_timeout'], it.initialized)
        if it.on:       # what the aiding did in the period (core.processing.status)
            lvl, texts = self._aiding_status.judge(c, accepted, self._mag_rx if it.use_mag else None,
                                                   math.degrees(it.inclination_stddev))
            level = max(level, lvl)
            message = '; '.join([message] + texts)
        if self.tf is not None:
            self.tf.refusals.flush()               # refused edges gathered since the last WARN
            if self.tf.waiting is not None:        # publish_tf on, nothing going out
                level, message = max(level, 1), f'{message}; /tf not published: {self.tf.waiting}'
            why = self.tf.yielding()               # another node publishes tf_child_frame's parent
            if why is not None:
                level, message = max(level, 1), f'{message}; {why}'
        missing = self._frame_missing(c)
        if missing is not None:
            level, message = max(level, 1), f'{message}; {missing}'
        # REP-107: the hardware is the IMU, named by its frame (imu_frame, else the messages')
        hw = self._p['imu_frame'] or (self._last_view.frame_id if self._last_view is not None else '') or 'none'
        fqn = self.get_fully_qualified_name()
        st = DiagnosticStatus(name=f'{fqn}: attitude integrator', hardware_id=hw, level=bytes([level]),
                              message=message)
        vals = {'integrator': it.config.integrator, 'rate_model': it.config.rate_model,
                'input_rate_hz': f'{self.input_rate:.2f}',
                'last_dt_s': f'{it.last_dt:.9f}', 'received': str(self._n_in),
                'rejected': str(rejected), 'window_received': str(received),
                'window_accepted': str(accepted),
                'bias_rad_s': ' '.join(f'{b:.6g}' for b in it.bias),
                'initialized': str(it.initialized),
                'time_since_last_sample_s': f'{since:.3f}' if since != math.inf else 'never',
                'imu_publishers': str(self.pump.publisher_count(self._imu_index)),
                'pose_subscribers': str(self.pub_pose.get_subscription_count()),
                'service_responses': str(self.pump.served)}
        if it.on:
            vals.update(self._aiding_values(it))
        vals.update({f'count_{k}': str(v) for k, v in c.items()})
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st, self._frequency_status(f'{fqn}: {self._imu_topic} topic status', hw, received, dt)]
        self.pub_diag.publish(arr)

    def _frequency_status(self, name, hw, events, window_s):
        # diagnostic_updater's FrequencyStatus of the IMU input over the last period (health.py)
        p = self._p
        level, message, values = frequency_status(events, window_s, self._n_in, p['expected_rate'],
                                                  p['rate_tolerance'])
        return DiagnosticStatus(name=name, hardware_id=hw, level=bytes([level]), message=message,
                                values=[KeyValue(key=k, value=v) for k, v in values])

    def _frame_missing(self, c):
        """What is missing, when IMU samples of the last period had a frame not joined to the body."""
        n = c['unknown_frame'] + c.get('frame_waiting', 0)
        last, self._n_unknown = self._n_unknown, n
        if n == last or self.proc.missing is None:
            return None
        what = 'waiting for TF (tf_frame_wait)' if c.get('frame_waiting', 0) and c['unknown_frame'] == 0 else \
            'samples rejected (unknown_frame)'
        return f'IMU frame {what}: {self.proc.missing}'

    def _aiding_values(self, it):
        # what the aiding did: the correction in force, the magnetometer's state, the sigmas
        vals = {'correction': it.aiding.correction, 'filter_step': 'compiled' if it.compiled_step else 'python',
                'inclination_stddev_deg': f'{math.degrees(it.inclination_stddev):.4g}',
                'accel_rejected_recently': str(it.accel_rejected_t is not None and it.stamp_ns is not None
                                               and it.stamp_ns - it.accel_rejected_t < 5_000_000_000)}
        if it.use_mag:
            vals['heading_stddev_deg'] = f'{math.degrees(it.heading_stddev):.4g}'
            vals['mag_received'] = str(self._mag_rx)
            vals['mag_status'] = self._aiding_status.mag_status
        return vals


class AttitudeNode(AttitudeBody, Node):
    """One integrator, one frame tree; IMU and services on a pump thread, parameters on the executor."""

    def __init__(self, **kwargs):
        """Declare parameters, load the frames file, create the interfaces (raises FramesKinError);
        the caller starts ``pump``."""
        super().__init__(NODE_NAME, **kwargs)
        self._setup()
        self._open_input()


USAGE = """usage: ros2 run frames_kin attitude_node [--ros-args [-p NAME:=VALUE]... [--params-file FILE]]

The attitude from imu/data_raw (and imu/mag with correction gravity_mag), published on
attitude/pose, attitude/euler, attitude/twist, imu/data, /diagnostics (with correction on also
imu/linear_acceleration and imu/linear_acceleration_world); frame services
transform_vector, set_attitude, reset_attitude, list_frames.

Parameters (name, default, range, unit): docs/parameters.md, or every one at its default in
  {params}
  (copy it and pass --ros-args --params-file FILE); on a running node:
  ros2 param describe /attitude_node NAME
Topics, QoS, services and diagnostics: docs/node.md."""


def _wants_help(argv):
    # -h/--help before --ros-args is ours (after it, ROS's own arguments); nothing starts
    ours = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    return '-h' in ours or '--help' in ours


def _start(node):
    node.pump.start()
    node.log_up()


def main(args=None):
    """Entry point of ``ros2 run frames_kin attitude_node``; ``--help`` prints the usage."""
    return run(args, AttitudeNode, _start, 'attitude_node')


_SPIN_WAKE_S = 0.2


def run(args, make, start, name):
    """Make the node, ``start(node)``, spin until shut down (both executables)."""
    if _wants_help(list(sys.argv[1:] if args is None else args[1:])):
        print(USAGE.format(params=share_file('config', 'params.yaml')))
        return 0
    rclpy.init(args=args)
    node = executor = None
    try:
        # Measured here: MultiThreadedExecutor(2) dropped ~90% of a 100 Hz IMU stream as soon
        # as a service client was connected; the IMU has its own thread (Pump), the executor
        # serves services, parameters and the timer.
        executor = SingleThreadedExecutor()
        node = make()
        executor.add_node(node)
        start(node)
        # spin() waits without a timeout and leaves it only on the wake-up of a shutdown; under
        # load a SIGTERM after a lifecycle transition was seen to leave it waiting for good
        # (the test's faulthandler dump). Look at the context every 0.2 s, as the pump does.
        while executor.context.ok():
            executor.spin_once(timeout_sec=_SPIN_WAKE_S)
    except FramesKinError as exc:
        print(f'{name}: configuration error: {exc}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that was publishing while SIGTERM/SIGINT shut the context down fails
        # with RCLError: that is the shutdown, not a fault. Anything else is re-raised.
        if rclpy.ok():
            raise
    finally:
        if node is not None and node.pump is not None:
            node.pump.stop()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
