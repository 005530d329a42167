# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's rules a sample at a time (attitude_node's IMU and magnetometer callbacks).

``Processor.imu`` takes one decoded ``sensor_msgs/Imu`` (stamp, frame id, rates, specific
force, whether the rates are valid) and returns what the node publishes for it, or None;
``Processor.mag`` queues one field. Rejections and events go to ``events(reason, detail)``
(the node's throttled log) and into ``counts()``. ``arrays.run`` applies the same rules to a
whole recording; test/test_node_equals_replay.py holds the two equal over real DDS.
"""
from . import decimation
from .enu import EnuPose
from .imu_data import ImuDataOrientation
from .linear_accel import LinearAccel
from .mounting import FrameWait, mag_override, Mounts, override_warning, rotate, sensor_frame
from .startup import check_frames
from .tf_out import TfOut
from ..attitude.aiding import AttitudeFilter, FILTER_COUNTS
from ..attitude.integrator import ACCEPTED_STATUSES
from ..attitude.mag_calibration import correct_field, from_params
from ..config import aiding_config, explicit_initial, integrator_config
from ..errors import FramesKinError

__all__ = ['Processor', 'Sample']

#: The node-level rejections (the integrator and the filter count the rest).
NODE_REJECTS = ('unknown_frame', 'mag_unknown_frame')


class Sample:
    """One accepted sample's state: stamp (ns), ``q`` q_frd_ned, ``w`` bias-corrected w_frd_ned
    (rad/s, frd), the sensor ``frame`` and its mounting ``q_mount`` (``static`` or moving), and
    ``f`` the specific force of the message (m/s^2, in ``frame``; None after a set)."""

    __slots__ = ('stamp', 'q', 'w', 'frame', 'q_mount', 'static', 'f')

    def __init__(self, stamp, q, w, frame, q_mount, static, f=None):
        """Plain fields."""
        self.stamp, self.q, self.w, self.frame, self.q_mount, self.static = stamp, q, w, frame, q_mount, static
        self.f = f


class Processor:
    """The integrator (with its aiding), the frame tree's body edge and every output rule."""

    def __init__(self, p, tree, events=None, warn=None):
        """``p``: the node's parameters (checked); ``tree``: its FrameTree; ``events(reason,
        detail)``: rejections and stream events; ``warn(text)``: one-off warnings."""
        self.tree = tree
        self.events = events or (lambda reason, detail='': None)
        self.warn = warn or (lambda text: None)
        check_frames(tree, p)
        self.filter = AttitudeFilter(integrator_config(p), aiding_config(p), explicit_initial(p))
        self.rejected = dict.fromkeys(NODE_REJECTS + (('frame_waiting',) if p['tf_listen'] else ()), 0)
        self.wait = FrameWait(p)
        self.missing = None                    # why the last sample's frame was not joined to the body
        self.n_accepted = 0
        self._moving_starts = 0
        self._rules(p)

    def _rules(self, p):
        self.p = p
        self.body = p['body_frame']
        self.mounts = Mounts(self.tree, self.body)
        self.mag_cal = from_params(p)
        self.imu_data = ImuDataOrientation(self.tree, p)
        self.enu = EnuPose(self.tree, p)
        self.lin_acc = LinearAccel(p)
        self.tf = TfOut(self.tree, p)
        self._override_warned = set()
        if self.enu.warning:
            self.warn(self.enu.warning)

    def reconfigure(self, p):
        """New parameter values at runtime (checked by the caller): the filter continues from
        its current attitude; the rules are rebuilt."""
        cfg, aid = integrator_config(p), aiding_config(p)
        if cfg != self.filter.config or aid != self.filter.aiding:
            self.filter.reconfigure(cfg, aid)
        self._rules(p)

    def _mount(self, frame, stamp, reason):
        # (q_body_sensor, static) or None after counting the rejection
        try:
            return self.mounts.of(frame, stamp)
        except FramesKinError as exc:
            if reason == 'unknown_frame':     # TF may bring it yet (FrameWait)
                reason = self.wait.reason(stamp)
            self.missing = f'{frame!r} is not joined to body_frame {self.body!r}: {exc}'
            self.rejected[reason] += 1
            if reason != 'frame_waiting':
                self.events(reason, str(exc))
            return None

    def _frame(self, header_frame, override, topic, name):
        # the frame the message is read in, warned about once per topic and header frame
        frame = sensor_frame(header_frame, override)
        if frame != header_frame and (topic, header_frame) not in self._override_warned:
            self._override_warned.add((topic, header_frame))
            self.warn(override_warning(frame, header_frame, topic, name))
        return frame

    def imu(self, stamp, header_frame, w_sensor, a_sensor, rates_valid=True):
        """One IMU sample (rates rad/s and specific force m/s^2 in the message's frame): the
        ``Sample`` to publish, or None (rejected, or left out by ``output_decimation``)."""
        frame = self._frame(header_frame, self.p['imu_frame'], 'IMU', 'imu_frame')
        m = self._mount(frame, stamp, 'unknown_frame')
        if m is None:
            return None
        q_m, static = m
        f = self.filter
        if f.use_mag:
            dropped = f.counts['mag_stale'], f.counts['mag_wrong_axes']
        status = f.update(stamp, rotate(q_m, w_sensor), rotate(q_m, a_sensor), rates_valid)
        if f.use_mag:                         # fields dropped inside the filter's queue: say so
            for k, n in zip(('mag_stale', 'mag_wrong_axes'), dropped):
                if f.counts[k] != n:
                    self.events(k, f'{f.counts[k] - n} at the IMU sample of stamp {stamp} ns')
        if status not in ACCEPTED_STATUSES:
            if status != 'awaiting_heading':      # held, not rejected: counted by the filter
                self.events(status)
            return None
        if status == 'initializing' and f.counts['moving_start'] != self._moving_starts:
            self._moving_starts = f.counts['moving_start']
            self.events('moving_start', f.last_message)
        elif status != 'accepted' and status != 'initializing':
            self.events(status, f.last_message)
            if status == 'time_jump_reset':
                self.tree.clear_history(self.body)
        q, w = f.q_at_stamp, f.angular_velocity
        self.set_body(stamp, q, w)
        self.n_accepted += 1
        if not decimation.published(self.n_accepted, self.p['output_decimation']):
            return None
        return Sample(stamp, q, w, frame, q_m, static, a_sensor)

    def set_body(self, stamp, q, w):
        """The body edge of the tree at ``stamp`` (history cleared when the stamp goes back)."""
        try:
            self.tree.set_dynamic(self.body, stamp, q, w=w)
        except FramesKinError:
            self.tree.clear_history(self.body)
            self.tree.set_dynamic(self.body, stamp, q, w=w)

    def mag(self, stamp, header_frame, field):
        """One magnetometer field (tesla, in its message's frame, or in ``mag_frame`` / ``imu_frame``
        where set: ``mounting.mag_override``) into the filter's queue, calibrated in that frame
        (``mag_hard_iron``, ``mag_soft_iron``) before its mounting rotation."""
        override, name = mag_override(self.p)
        m = self._mount(self._frame(header_frame, override, 'imu/mag', name), stamp, 'mag_unknown_frame')
        if m is None:
            return
        if self.mag_cal is not None:
            field = correct_field(self.mag_cal, field)
        status = self.filter.add_mag(stamp, rotate(m[0], field))
        if status != 'queued':
            self.events(status)

    def stddev(self):
        """The filter's (inclination, heading) 1-sigma in rad, or None with correction off."""
        f = self.filter
        return (f.inclination_stddev, f.heading_stddev) if f.on else None

    def counts(self):
        """Accepted, rejected and event counts by reason (the aiding's only when it runs)."""
        c = dict(self.filter.counts)
        c.update(self.rejected)
        return shown_counts(c, self.filter.on)


def shown_counts(counts, aided):
    """``counts`` without the aiding's counters where the aiding does not run (in place)."""
    if not aided:
        for k in FILTER_COUNTS + ('mag_unknown_frame',):
            counts.pop(k, None)
    return counts
