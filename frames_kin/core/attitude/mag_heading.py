# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Heading from the magnetometer, with magnetic-disturbance rejection.

Works on the field already rotated into the levelled frame (NED axes, heading still free):
its azimuth ``atan2(m_e, m_n)`` says where magnetic north lies. The heading offset ``delta``
(rad, about down) follows ``declination - azimuth`` with first-order gain
``1 - exp(-dt / tau)``; the first samples take at least ``1/N`` of the disagreement so the
heading is found from the data at once.

Disturbances: the field's norm and dip (angle below the horizon) are low-passed
(``current_tau``) and compared with a reference learned from undisturbed data (``ref_tau``).
Off by more than ``norm_threshold`` (relative) or ``dip_threshold`` (rad), the field is
disturbed and corrections stop for up to ``max_rejection_time`` s (after that they go on at
1/``rejection_factor`` of the gain). A field that stays steady at new values is accepted as
the new reference after ``new_time`` s of turning faster than ``new_min_rate``.

The first reference is learned from any field that stays steady for ``new_first_time`` s, at
rest or turning slowly too (a robot that stands still or turns slowly must get a heading); until
then nothing can be rejected and every field is used. A first reference learned without
``new_first_time`` s of turning is provisional: fields are used with it at rest and in slow
turns, but not while turning faster than ``new_min_rate`` until ``new_first_time`` s of such
turning confirm it (as VQF waits for turns before its first reference: the field where a robot
stood can differ from the field along its way), and a steady field that disagrees with it for
that long replaces it. The fast start (``k_init``, at least ``1/N`` of the disagreement) never overrides a
rejection: a disturbance early in the run is rejected like a later one.

Axes: a field read in axes other than the IMU's (FRD values stamped with a FLU frame, a
magnetometer mounted apart from the IMU with the IMU's frame_id) does not stay still in the
levelled frame when the body turns: its azimuth turns with the body's heading (twice as fast
for a half-turn mix-up), where a field in the right axes keeps its azimuth. Over each
``AXES_TURN`` of heading change made turning at ``AXES_MIN_RATE`` or faster (at rest the heading's
jitter is noise, which the field's need not follow), the azimuth's change along the turn is compared with the
turn; at more than ``AXES_RATIO`` of it the fields are refused (``wrong_axes``) until a later
turn agrees again.
"""
import math

from .lowpass import LowPass

__all__ = ['AXES_MIN_RATE', 'AXES_RATIO', 'AXES_TURN', 'CURRENT_TAU', 'MagHeading', 'MIN_UNDISTURBED_TIME',
           'NEW_FIRST_TIME', 'NEW_TIME',
           'REF_TAU', 'REJECTION_FACTOR']

# VQF's constants of the disturbance rejection (Laidig & Seel 2023, its published defaults); not
# parameters of the node: the aiding passes them to MagHeading.
#: magCurrentTau, s: low-pass of the field's norm and dip before they are compared.
CURRENT_TAU = 0.05
#: magRefTau, s: how fast the reference norm and dip follow undisturbed data.
REF_TAU = 20.0
#: magNewTime, s: turning faster than new_min_rate before a steady new field becomes the reference.
NEW_TIME = 20.0
#: magNewFirstTime, s: the same for the very first reference.
NEW_FIRST_TIME = 5.0
#: magMinUndisturbedTime, s: agreeing with the reference before the field counts as undisturbed.
MIN_UNDISTURBED_TIME = 0.5
#: magRejectionFactor: the gain is divided by it after max_rejection_time, and rejection time
#: is paid back this many times faster while undisturbed.
REJECTION_FACTOR = 2.0

#: heading change (rad) over which the field's azimuth is compared with the body's turn
AXES_TURN = 0.5 * math.pi
#: the low-passed rate (rad/s) below which the comparison pauses: at rest and in the slowest turns
#: the heading's changes are noise and bias, which a field in the right axes need not follow
AXES_MIN_RATE = math.radians(2.0)
#: the azimuth's change along the turn, as a share of the turn, beyond which the field's axes are
#: not the IMU's (a field in the right axes: about 0, up to 1.16 in the BROAD trials' fast motions, a
#: tilt error moving the field's azimuth under a steep dip; a half-turn mix-up of two axes: 2; a
#: hard-iron offset of 30 % of the horizontal field: under 0.4)
AXES_RATIO = 1.5

_TWO_PI = 2.0 * math.pi


def _wrap(a):
    if a > math.pi:
        return a - _TWO_PI
    if a < -math.pi:
        return a + _TWO_PI
    return a


def gain(tau, dt):
    """First-order gain ``1 - exp(-dt / tau)``; 0 for ``tau < 0``, 1 for ``tau == 0``."""
    if tau < 0.0:
        return 0.0
    if tau == 0.0:
        return 1.0
    return 1.0 - math.exp(-dt / tau)


class MagHeading:
    """``update(m_lev, dt, gyro_lp_norm)`` per magnetometer sample; ``delta`` after it."""

    __slots__ = ('tau', 'declination', 'current_tau', 'ref_tau', 'norm_threshold',
                 'dip_threshold', 'new_time', 'new_first_time', 'new_min_rate',
                 'min_undisturbed_time', 'max_rejection_time', 'rejection_factor', 'reject',
                 '_lp', 'delta', 'k_init', 'disturbed', 'ref_norm', 'ref_dip', 'undisturbed_t',
                 'reject_t', 'cand_norm', 'cand_dip', 'cand_t', 'cand_steady_t', 'provisional',
                 'last_disagreement', 'rejected', 'norm', 'dip', 'wrong_axes', 'axes_ok', '_yaw', '_az', '_turn',
                 '_along')

    def __init__(self, tau, declination, current_tau, ref_tau, norm_threshold, dip_threshold,
                 new_time, new_first_time, new_min_rate, min_undisturbed_time,
                 max_rejection_time, rejection_factor, reject=True):
        """Times in s, angles in rad, rates in rad/s."""
        self.tau = tau
        self.declination = declination
        self.current_tau = current_tau
        self.ref_tau = ref_tau
        self.norm_threshold = norm_threshold
        self.dip_threshold = dip_threshold
        self.new_time = new_time
        self.new_first_time = new_first_time
        self.new_min_rate = new_min_rate
        self.min_undisturbed_time = min_undisturbed_time
        self.max_rejection_time = max_rejection_time
        self.rejection_factor = rejection_factor
        self.reject = reject
        self._lp = LowPass(2, current_tau)
        self.reset()

    def reset(self, delta=0.0, known=False):
        """Heading offset ``delta`` (rad); ``known`` skips the fast start (an explicit heading)."""
        self._lp.reset()
        self.delta = float(delta)
        self.k_init = 0.0 if known else 1.0
        self.disturbed = True
        self.ref_norm = 0.0
        self.ref_dip = 0.0
        self.undisturbed_t = 0.0
        self.reject_t = -1.0
        self.cand_norm = -1.0
        self.cand_dip = 0.0
        self.cand_t = 0.0              # the candidate steady while turning (s)
        self.cand_steady_t = 0.0       # the candidate steady at any rate (s)
        self.provisional = False       # the reference was learned without turning
        self.last_disagreement = 0.0
        self.rejected = False          # the last sample's correction was withheld
        self.norm = 0.0
        self.dip = 0.0
        self.wrong_axes = False        # the field turns with the body: refused
        self.axes_ok = False           # a quarter turn has found the field's axes the IMU's
        self._yaw = None               # the body's heading (6D) and the field's azimuth, last sample
        self._az = 0.0
        self._turn = 0.0               # |heading change| summed over the current comparison (rad)
        self._along = 0.0              # the azimuth's change along the turn, summed (rad)

    def _check_axes(self, m, yaw, gyro_lp_norm):
        # compare the field's azimuth change with the body's turn (see the module's Axes)
        az = math.atan2(m[1], m[0])
        if self._yaw is not None and gyro_lp_norm >= AXES_MIN_RATE:
            dy = _wrap(yaw - self._yaw)
            da = _wrap(az - self._az)
            if dy > 0.0:
                self._turn += dy
                self._along += da
            elif dy < 0.0:
                self._turn -= dy
                self._along -= da
            if self._turn >= AXES_TURN:
                self.wrong_axes = self._along > AXES_RATIO * self._turn or -self._along > AXES_RATIO * self._turn
                self.axes_ok = not self.wrong_axes
                self._turn = self._along = 0.0
        self._yaw, self._az = yaw, az

    def update(self, m, dt, gyro_lp_norm, yaw=None):
        """One field sample ``m`` (any unit, levelled NED axes) ``dt`` s after the previous one;
        ``yaw``: the body's heading in the levelled frame (rad), for the axes check (None: none)."""
        if yaw is not None:
            self._check_axes(m, yaw, gyro_lp_norm)
        n = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
        k = gain(self.tau, dt)
        if self.reject:
            nd = [n, math.asin(max(-1.0, min(1.0, m[2] / n)))]
            if self.current_tau > 0.0:
                nd = self._lp.step(nd, dt)
            norm, dip = nd
            self.norm, self.dip = norm, dip
            nth, dth = self.norm_threshold, self.dip_threshold
            kref = gain(self.ref_tau, dt)
            no_ref = self.ref_norm == 0.0
            if abs(norm - self.ref_norm) < nth * self.ref_norm and abs(dip - self.ref_dip) < dth:
                self.undisturbed_t += dt
                if self.undisturbed_t >= self.min_undisturbed_time:
                    self.disturbed = False
                    self.ref_norm += kref * (norm - self.ref_norm)
                    self.ref_dip += kref * (dip - self.ref_dip)
            else:
                self.undisturbed_t = 0.0
                self.disturbed = True
            # a new field that stays steady becomes the reference
            if abs(norm - self.cand_norm) < nth * self.cand_norm and abs(dip - self.cand_dip) < dth:
                if gyro_lp_norm >= self.new_min_rate:
                    self.cand_t += dt
                self.cand_steady_t += dt
                self.cand_norm += kref * (norm - self.cand_norm)
                self.cand_dip += kref * (dip - self.cand_dip)
                first = self.new_first_time
                if self.disturbed and (self.cand_t >= self.new_time or (
                        (no_ref or self.provisional) and self.cand_t >= first) or (
                        no_ref and self.cand_steady_t >= first)):
                    self.ref_norm = self.cand_norm
                    self.ref_dip = self.cand_dip
                    self.provisional = self.cand_t < first
                    self.disturbed = False
                    self.undisturbed_t = self.min_undisturbed_time
                elif self.provisional and not self.disturbed and self.cand_t >= first:
                    self.provisional = False   # confirmed while turning
            else:
                self.cand_t = 0.0
                self.cand_steady_t = 0.0
                self.cand_norm = norm
                self.cand_dip = dip
            self.rejected = False
            if no_ref:
                pass                           # nothing to reject against yet: the field is used
            elif self.disturbed:
                if self.reject_t <= self.max_rejection_time:
                    self.reject_t += dt
                    k = 0.0
                    self.rejected = True
                else:
                    k /= self.rejection_factor
            else:
                self.reject_t = max(self.reject_t - self.rejection_factor * dt, 0.0)
                if self.provisional and gyro_lp_norm >= self.new_min_rate:
                    k = 0.0                    # turning on a reference not yet confirmed in turns
                    self.rejected = True
        if self.wrong_axes:
            k = 0.0
            self.rejected = True
        # where the levelled field says north is, against where delta puts it
        dis = _wrap(self.declination - math.atan2(m[1], m[0]) - self.delta)
        self.last_disagreement = dis
        if self.k_init != 0.0 and not self.rejected:
            if k < self.k_init:
                k = self.k_init
            self.k_init = self.k_init / (self.k_init + 1.0)
            if self.k_init * self.tau < dt:
                self.k_init = 0.0
        self.delta = _wrap(self.delta + k * dis)
