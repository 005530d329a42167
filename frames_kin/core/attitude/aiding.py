# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Gravity and magnetometer aiding on top of the project's own propagation.

``AttitudeFilter`` keeps the integrator's attitude as a strapdown frame and corrects it from
the left, in the manner of VQF (Laidig & Seel, Information Fusion 91, 2023): ::

    q_frd_ned = q_heading(delta) (x) q_incl (x) q_frd_gyr

- ``q_frd_gyr``: the integrator (any method, every stream rule) fed with the rates minus
  the online bias estimate;
- ``q_incl``: the inclination correction. The specific force is rotated into the strapdown
  frame, where it is nearly still, and low-passed there (``accel_time_constant``); each
  sample, ``q_incl`` turns that filtered direction onto up (-z in NED). Short accelerations
  average out in the filter; a sample whose direction disagrees with the current estimate by
  more than ``accel_rejection_deg`` is not fed to it (counted as rejected; after
  ``accel_rejection_timeout`` s of rejections in a row the estimate is assumed wrong and the
  samples are taken again);
- ``q_heading``: a rotation about down by ``delta``, which turns the horizontal magnetic field
  to ``magnetic_declination_deg`` east of north (``mag_heading.MagHeading``; rejected while
  the field's norm or dip is off);
- the bias: ``gyro_bias.BiasEstimator`` from rest (``rest.RestDetector``) and from the
  inclination correction in motion.

With correction on and no initial attitude set, the attitude comes from the data: the first
specific-force sample levels it and the first magnetometer sample finds north. An initial
attitude set explicitly (``initial_quaternion``, ``initial_euler_deg``, or a source other
than ``auto``) is the start instead, and the filters start in agreement with it.

Magnetometer samples are queued (``add_mag``) and applied once each, in stamp order, as soon
as an IMU sample at or after their stamp has been processed, levelled with the 6D attitude
(``q_incl (x) q_frd_gyr``) of the first IMU stamp at or after theirs, which the filter keeps
for ``mag_max_age``: a sample that arrives late (after later IMU samples) corrects the heading
exactly as it would have on time; only the outputs published meanwhile lack it. A sample older
than ``mag_max_age`` is dropped (``mag_stale``).

The orientation uncertainty (``inclination_stddev``, ``heading_stddev``) is a variance that
grows with the gyro's uncertainty and is drawn towards what the aiding supports; see
docs/aiding.md.
"""
from collections import deque
from dataclasses import dataclass, fields
import math
from operator import attrgetter

from . import mag_heading as mh
from .gyro_bias import BiasEstimator, SIGMA_FORGET
from .integrator import ACCEPTED_STATUSES, AttitudeIntegrator, IntegratorConfig, STATUS_CODE, STATUSES
from .lowpass import LowPass
from .rest import RestDetector
from .._native import c_order, kernels
from ..config.schema import config_fields, initial_attitude_set, PARAMETERS, validate_fields
from ..geometry.quaternion import multiply_tuples, rotate_tuple

__all__ = ['AidingConfig', 'AttitudeFilter', 'CORRECTIONS', 'initial_attitude_explicit',
           'orientation_variances']

CORRECTIONS = PARAMETERS['correction'].choices
_D2R = math.pi / 180.0


@dataclass(frozen=True)
@config_fields('correction')
class AidingConfig:
    """The aiding options; the names, defaults, units and ranges are the ROS parameters'
    (config/schema.py, docs/parameters.md), checked as the node checks them.

    Every default serves every recording: VQF's published defaults where VQF has the same
    quantity, except ``bias_sigma_motion`` (half of VQF's; docs/aiding.md gives the sweep behind it).
    """

    def __post_init__(self):
        """Validate every field (schema.validate); raise ConfigError naming the offending one."""
        validate_fields(self)

    @classmethod
    def from_dict(cls, d):
        """Build from a parameter dict (unknown keys ignored)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def initial_attitude_explicit(params):
    """Whether a parameter dict sets the initial attitude (else, with correction on, the data
    gives it): a source other than ``auto``, or a non-default quaternion or Euler angles."""
    return bool(initial_attitude_set(params))


def orientation_variances(stddev):
    """Diagonal of an orientation covariance (rad^2, about the world's x, y, z axes, up or down
    as z) from ``(..., 2)`` inclination and heading 1-sigma (rad): the inclination sigma is
    per horizontal axis."""
    import numpy as np
    sd = np.asarray(stddev, dtype=float)
    return np.stack((sd[..., 0] ** 2, sd[..., 0] ** 2, sd[..., 1] ** 2), axis=-1)


_IDENTITY = (1.0, 0.0, 0.0, 0.0)
#: the heading variance when nothing is known: uniform over a turn, (2 pi)^2 / 12 rad^2
_P_HEAD0 = math.pi ** 2 / 3.0
#: the heading loop's integral term (``mag_bias_time_constant``) learns only while turning slower
#: than this (rad/s), from a disagreement clipped to HEADING_BIAS_CLIP (rad): _heading_bias
HEADING_BIAS_MAX_RATE = math.radians(20.0)
HEADING_BIAS_CLIP = math.radians(5.0)
#: Diagnostics counters of the filter (besides the integrator's).
FILTER_COUNTS = ('accel_missing', 'accel_rejected', 'mag_applied', 'mag_rejected',
                 'mag_invalid', 'mag_out_of_order', 'mag_stale', 'awaiting_heading', 'mag_wrong_axes')


class AttitudeFilter:
    """Propagation plus aiding; the same interface as ``AttitudeIntegrator`` where they meet.

    ``update(stamp_ns, rate, accel=None, rates_valid=True)`` per IMU sample returns the
    integrator's status; ``add_mag(stamp_ns, field)`` queues a magnetometer sample (any unit,
    body axes). ``q_at_stamp`` is ``q_frd_ned``; ``counts`` holds the integrator's counts and
    ``FILTER_COUNTS``. With ``correction: none`` it is the integrator, bit for bit.

    Where ``compiled_batch`` holds (and not ``pure_python``), ``update`` and ``add_mag`` are the
    compiled step (``_kernels.FilterState``, the one ``filter_batch`` loops over), bit for bit
    this class's Python step; everything read after a step comes from its state.
    """

    def __init__(self, config=None, aiding=None, explicit_initial=False, integrator_cls=None, pure_python=False):
        """``config``: IntegratorConfig; ``aiding``: AidingConfig; ``explicit_initial``: the
        initial attitude was set (``initial_attitude_explicit``); ``pure_python``: the Python step
        even where the compiled one could run."""
        self._cls = integrator_cls or AttitudeIntegrator
        self._pure = bool(pure_python)
        self._k = None
        self.config = config if config is not None else IntegratorConfig()
        self.aiding = aiding if aiding is not None else AidingConfig()
        self.explicit_initial = bool(explicit_initial)
        self.it = self._cls(self._integrator_config())
        self.counts = self.it.counts
        for k in FILTER_COUNTS:
            self.counts[k] = 0
        self._build()
        self._parked = deque()
        self.reset()
        self._attach()

    # -- set-up -----------------------------------------------------------------------------

    def _integrator_config(self):
        return self.config

    def _build(self):
        a = self.aiding
        self.on = a.correction != 'none'
        self.use_mag = a.correction == 'gravity_mag'
        self._acc_lp = LowPass(3, a.accel_time_constant)
        self._R_lp = LowPass(9, a.accel_time_constant)
        self._Rb_lp = LowPass(2, a.accel_time_constant)
        self.rest = RestDetector(a.rest_time_constant, a.rest_gyro_threshold,
                                 a.rest_accel_threshold, a.rest_min_duration, a.bias_clip)
        self.bias_kf = BiasEstimator(a.bias_sigma_init, a.bias_forgetting_time, a.bias_clip,
                                     a.bias_sigma_motion, a.bias_vertical_factor, a.bias_sigma_rest)
        self.mag = mh.MagHeading(a.mag_time_constant, a.magnetic_declination_deg * _D2R, mh.CURRENT_TAU, mh.REF_TAU,
                                 a.mag_norm_threshold, a.mag_dip_threshold_deg * _D2R, mh.NEW_TIME,
                                 mh.NEW_FIRST_TIME, a.mag_new_min_rate, mh.MIN_UNDISTURBED_TIME,
                                 a.mag_max_rejection_time, mh.REJECTION_FACTOR, a.mag_rejection)
        self._cos_reject = math.cos(a.accel_rejection_deg * _D2R) if a.accel_rejection_deg > 0 else -2.0

    def reset(self, q_frd_ned=None):
        """Back to the start (the integrator's reset, the filters' start)."""
        self.it.reset(q_frd_ned)
        known = q_frd_ned is not None or self.explicit_initial
        self._reset_filters(known)
        if self._k is not None:
            self._k.reset(known)

    def _attach(self, rebuilt=False):
        # the compiled step where it runs this filter, started from the Python state (just
        # reset, or ``rebuilt`` by reconfigure); update and add_mag become its methods
        self._k = None
        self.__dict__.pop('update', None)
        self.__dict__.pop('add_mag', None)
        if self._pure or not self.compiled_batch:
            return
        k = kernels.FilterState(self.it, self._kernel_params(), self._kernel_flags(), STATUS_CODE, STATUSES,
                                FILTER_COUNTS, self.counts)
        if rebuilt:               # the parts _build made anew, what reconfigure keeps, _set_all
            k.fresh()
            k.set_carried((self._mags, self._parked, self._mag_stamp, self._mag_received, self._aided_once,
                           self._t_aided, self._heading_found, self._P_incl, self._P_head))
            k.set_all()
        self._k = k
        self.update = k.update
        self.add_mag = k.add_mag

    def _detach(self):
        # the compiled step's state that outlives a rebuild, back into the Python attributes
        k = self._k
        if k is None:
            return
        (mags, parked, self._mag_stamp, self._mag_received, self._aided_once, self._t_aided,
         self._heading_found, self._P_incl, self._P_head) = k.carried()
        self._mags, self._parked = deque(mags), deque(parked)
        self._k = None
        self.__dict__.pop('update', None)
        self.__dict__.pop('add_mag', None)

    def _kernel_flags(self):
        return (self._known, self.explicit_initial, len(ACCEPTED_STATUSES), STATUS_CODE['time_jump_reset'],
                STATUS_CODE['awaiting_heading'])

    def _reset_filters(self, known):
        self.q_incl = _IDENTITY
        self.bias_kf.reset(self.it.bias)
        self.rest.reset()
        self._acc_lp.reset()
        self._R_lp.reset()
        self._Rb_lp.reset()
        self._known = known               # start from the set attitude, not from the data
        self.mag.reset(0.0, known)
        # a parked epoch (fields that jumped back, add_mag) becomes the queue; the old one is dropped
        self._mags, self._parked = self._parked, deque()
        self._mag_stamp = None            # stamp of the last applied magnetometer sample
        self._hist = deque()              # (stamp, q_incl, q_frd_gyr, gyro_lp) per IMU sample, mag_max_age back
        self._exc = None                  # held-back samples of an excursion
        self._exc_v = [0.0, 0.0]
        self._exc_t = 0.0
        self._exc_moved = False
        self.accel_rejected_t = None      # stamp of the last dropped excursion
        self._mag_received = bool(self._mags)
        self._aided_once = False
        self._t_aided = None              # stamp of the first aided sample
        self._heading_found = False       # a field has been used since the start
        self._P_incl = (self.aiding.bias_sigma_init * 10.0) ** 2 if not known else 0.0
        self._P_head = 0.0 if known else _P_HEAD0
        self.q = self._compose()

    def reconfigure(self, config, aiding=None):
        """New settings mid-stream, continuing from the current attitude."""
        q = self.q_at_stamp
        self.config = config
        if aiding is not None and aiding != self.aiding:
            self._detach()                # the Python step rebuilds; the compiled one starts from it
            self.aiding = aiding
            self._build()
            self.it.reconfigure(self._integrator_config())
            self._set_all(q)
            self._attach(rebuilt=True)
        else:
            self.it.reconfigure(self._integrator_config())
            if self._k is not None:
                self._k.mag_jump_ns = self._KERNEL_PARAMS['mag_jump_ns'](self)
            self._set_all(q)

    def set_attitude(self, q_frd_ned):
        """Make ``q_frd_ned`` the attitude at the last stamp (the set-attitude service); the
        corrections restart from it (they do not undo it at once)."""
        self._set_all(tuple(map(float, q_frd_ned)))

    def _set_all(self, q):
        self.it.set_attitude(q)
        if self._k is not None:
            self._k.set_all()
            return
        self.q_incl = _IDENTITY
        self.mag.delta = 0.0
        self.mag.k_init = 0.0
        self._acc_lp.reset()              # the filtered direction restarts at the set attitude
        self._R_lp.reset()
        self._Rb_lp.reset()
        self._exc = None
        self._known = True
        self._hist.clear()                # the set attitude is the only one known now
        self.q = self._compose()

    #: _filter.c's parameter block by name (FILTER_PARAMS there), each from the built parts
    _KERNEL_PARAMS = {
        'online_bias': lambda f: float(f.aiding.online_bias),
        'use_mag': lambda f: float(f.use_mag),
        'acc_tau': lambda f: f.aiding.accel_time_constant,
        'mag_tau': lambda f: f.aiding.mag_time_constant,
        'acc_floor': lambda f: (f.aiding.accel_stddev_floor_deg * _D2R) ** 2,
        'mag_floor': lambda f: (f.aiding.mag_stddev_floor_deg * _D2R) ** 2,
        'mag_max_age': lambda f: f.aiding.mag_max_age,
        'p_incl0': lambda f: (f.aiding.bias_sigma_init * 10.0) ** 2,
        'p_head0': lambda f: _P_HEAD0,
        'bias_sigma_init': lambda f: f.bias_kf.sigma_init,
        'bias_forgetting_time': lambda f: f.bias_kf.forgetting_time,
        'bias_clip': lambda f: f.bias_kf.clip,
        'bias_sigma_motion': lambda f: f.bias_kf.sigma_motion,
        'bias_vertical_factor': lambda f: f.bias_kf.vertical_factor,
        'bias_sigma_rest': lambda f: f.bias_kf.sigma_rest,
        'bias_sigma_forget': lambda f: SIGMA_FORGET,
        'rest_tau_gyro': lambda f: f.rest._lp_w.tau,
        'rest_tau_accel': lambda f: f.rest._lp_f.tau,
        'rest_gyro_threshold': lambda f: f.rest.gyro_threshold,
        'rest_accel_threshold': lambda f: f.rest.accel_threshold,
        'rest_min_duration': lambda f: f.rest.min_duration,
        'rest_max_rate': lambda f: f.rest.max_rate,
        'heading_tau': lambda f: f.mag.tau,
        'heading_declination': lambda f: f.mag.declination,
        'heading_current_tau': lambda f: f.mag.current_tau,
        'heading_ref_tau': lambda f: f.mag.ref_tau,
        'heading_norm_threshold': lambda f: f.mag.norm_threshold,
        'heading_dip_threshold': lambda f: f.mag.dip_threshold,
        'heading_new_time': lambda f: f.mag.new_time,
        'heading_new_first_time': lambda f: f.mag.new_first_time,
        'heading_new_min_rate': lambda f: f.mag.new_min_rate,
        'heading_min_undisturbed_time': lambda f: f.mag.min_undisturbed_time,
        'heading_max_rejection_time': lambda f: f.mag.max_rejection_time,
        'heading_rejection_factor': lambda f: f.mag.rejection_factor,
        'heading_reject': lambda f: float(f.mag.reject),
        'lp_acc_tau': lambda f: f._acc_lp.tau,
        'lp_R_tau': lambda f: f._R_lp.tau,
        'lp_Rb_tau': lambda f: f._Rb_lp.tau,
        'mag_jump_ns': lambda f: f.config.time_jump_threshold * 1e9,
        'mag_bias_tau': lambda f: f.aiding.mag_bias_time_constant,
    }
    #: their order in the C module (its FILTER_PARAM_NAMES), checked at import: ImportError
    #: unless it has the same names
    _KERNEL_PARAM_ORDER = c_order('FILTER_PARAM_NAMES', _KERNEL_PARAMS)

    def _kernel_params(self):
        # the numbers of the compiled twin, in its order
        return tuple(self._KERNEL_PARAMS[n](self) for n in self._KERNEL_PARAM_ORDER)

    @property
    def compiled_step(self):
        """Whether ``update`` and ``add_mag`` run the compiled step (``compiled_batch``, and not
        ``pure_python``)."""
        return self._k is not None

    @property
    def compiled_batch(self):
        """Whether ``core.attitude.batch.filter_run`` can run this filter in C: the kernels are built,
        the correction is on and the excursion gate is off (the default)."""
        return (self.on and self._cos_reject < -1.0 and kernels is not None
                and type(self.it) is AttitudeIntegrator
                and issubclass(AttitudeIntegrator, kernels.IntegratorBase))

    # -- per sample -------------------------------------------------------------------------

    def add_mag(self, stamp_ns, m):
        """Queue one magnetometer sample (stamp int ns, field in body axes, any unit)."""
        if not self.use_mag:
            return 'ignored'
        mx, my, mz = (float(v) for v in m)
        n2 = mx * mx + my * my + mz * mz
        if not (1e-300 < n2 < math.inf):     # NaN, inf, zero, or a norm that underflows
            self.counts['mag_invalid'] += 1
            return 'mag_invalid'
        last = self._mags[-1][0] if self._mags else self._mag_stamp
        if last is None or stamp_ns > last:
            self._mags.append((int(stamp_ns), (mx, my, mz)))
            self._mag_received = True
            return 'queued'
        # back beyond time_jump_threshold (a bag loop, a driver restart): a new epoch, parked
        # until the IMU's stamps jump back too and the filter restarts; the current one goes on
        parked = self._parked
        if not last - stamp_ns > self.config.time_jump_threshold * 1e9 or (parked and stamp_ns <= parked[-1][0]):
            self.counts['mag_out_of_order'] += 1
            return 'mag_out_of_order'
        parked.append((int(stamp_ns), (mx, my, mz)))
        self._mag_received = True
        return 'queued'

    def update(self, stamp_ns, rate, accel=None, rates_valid=True):
        """One IMU sample; returns the integrator's status (see ``AttitudeIntegrator.update``)."""
        it = self.it
        if not self.on:
            return it.update(stamp_ns, rate, accel, rates_valid)
        if accel is not None:             # read before any state changes (an unreadable one raises)
            fx, fy, fz = (float(v) for v in accel)
        t_prev = it.stamp_ns
        if self._mags and t_prev is not None:
            self._apply_mags(t_prev)
        if self.aiding.online_bias and it.initialized:
            it.bias = tuple(self.bias_kf.b)
        status = it.update(stamp_ns, rate, accel, rates_valid)
        if status not in ACCEPTED_STATUSES:
            return status
        if status == 'time_jump_reset':
            self._reset_filters(self.explicit_initial)
        if not it.initialized:
            if self.use_mag:
                self._remember()
            return status
        if not self._aided_once:
            self.bias_kf.b = list(it.bias)
            self._aided_once = True
            self._t_aided = stamp_ns
        dt = it.last_dt
        w = rate
        self.rest.gyro((float(w[0]), float(w[1]), float(w[2])), dt)
        ok = accel is not None
        if ok:
            s = abs(fx) + abs(fy) + abs(fz)
            ok = 0.0 < s < math.inf
        if ok:
            self._accel_step((fx, fy, fz), dt)
        else:
            self.counts['accel_missing'] += 1
            self.bias_kf.update(dt, None, None, False)
        self._grow(dt)
        if self.use_mag:
            self._remember()
        if self._mags:
            self._apply_mags(stamp_ns)
        self.q = self._compose()
        if status == 'accepted' and self._awaiting_heading(stamp_ns):
            self.counts['awaiting_heading'] += 1
            return 'awaiting_heading'
        return status

    def _awaiting_heading(self, stamp_ns):
        # gravity_mag with the heading from the data: no output before the first field is used,
        # for at most mag_max_age (a field later than that would be dropped anyway), so that no
        # attitude goes out with the heading of the first sample's guess (as imu_tools' filter
        # waits for its first field)
        return (self.use_mag and not self._known and not self._heading_found
                and not stamp_ns - self._t_aided > self.aiding.mag_max_age * 1e9)

    def _remember(self):
        # the state a field stamped up to this IMU stamp is levelled with (``_state_at``); kept
        # as it is, multiplied out only for the samples a field needs
        t = self.it.stamp_ns
        h = self._hist
        h.append((t, self.q_incl, self.it.q_at_stamp, tuple(self.rest.gyro_lp)))
        oldest = t - int(self.aiding.mag_max_age * 1e9) - 1       # no field older is applied
        while h[0][0] < oldest:
            h.popleft()

    def _state_at(self, s):
        # (q6, |gyro_lp|) at the first IMU stamp at or after field stamp s: a late field is
        # levelled with the attitude of its own time, not the current one (the heading
        # offset delta it corrects is the current one: only fields change it)
        h = self._hist
        if not h:
            q_incl, q_g, g = self.q_incl, self.it.q_at_stamp, self.rest.gyro_lp
        else:
            i = len(h) - 1
            while i > 0 and h[i - 1][0] >= s:
                i -= 1
            _, q_incl, q_g, g = h[i]
        return multiply_tuples(q_incl, q_g), math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])

    def _accel_step(self, f, dt):
        self.rest.accel(f, dt)
        q_g = self.it.q_at_stamp
        f_g = rotate_tuple(q_g, f)
        if self._cos_reject < -1.0 or self._acc_lp.s0 is None:
            self._feed(f_g, dt, q_g, self.rest.at_rest, self.rest.gyro_lp)
            return
        # an excursion: from a sample whose direction is off by more than accel_rejection_deg,
        # samples are held back while the horizontal velocity they add up to is followed
        u = rotate_tuple(self.q_incl, f_g)
        off = -u[2] < self._cos_reject * math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
        exc = self._exc
        if exc is None:
            if not off:
                self._feed(f_g, dt, q_g, self.rest.at_rest, self.rest.gyro_lp)
                return
            exc = self._exc = []
            self._exc_v = [0.0, 0.0]
            self._exc_t = 0.0
            self._exc_moved = False
        exc.append((f_g, dt, q_g, self.rest.at_rest, self.rest.gyro_lp))
        v = self._exc_v
        v[0] += u[0] * dt
        v[1] += u[1] * dt
        self._exc_t += dt
        a = self.aiding
        slow = v[0] * v[0] + v[1] * v[1] < a.accel_release_velocity ** 2
        if not slow:
            self._exc_moved = True
        if slow and (self._exc_moved or not off):
            # back to the velocity it started from (or never away from it): the accelerations
            # average out in the low-pass, so they are fed after all
            self._exc = None
            for item in exc:
                self._feed(*item)
        elif self._exc_t > a.accel_rejection_time:
            # a lasting change of velocity: the samples would tilt the estimate; drop them
            self._exc = None
            self.counts['accel_rejected'] += len(exc)
            self.accel_rejected_t = self.it.stamp_ns

    def _feed(self, f_g, dt, q_g, at_rest, gyro_lp):
        # one specific-force sample (strapdown axes) into the inclination filter and the bias
        if self._known and self._acc_lp.s0 is None and self._acc_lp.count == 0:
            # a set attitude: the filter starts at the direction it implies (no correction yet)
            n = math.sqrt(f_g[0] * f_g[0] + f_g[1] * f_g[1] + f_g[2] * f_g[2])
            self._acc_lp.seed(rotate_tuple(_conj(self.q_incl), (0.0, 0.0, -n)))
        lp = self._acc_lp.step(f_g, dt)
        u = rotate_tuple(self.q_incl, lp)
        n = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
        if n == 0.0:
            return
        ax, ay, az = u[0] / n, u[1] / n, u[2] / n
        # the shortest rotation taking (ax, ay, az) to (0, 0, -1), applied from the left
        cw = math.sqrt(max(0.5 * (1.0 - az), 0.0))
        c = (cw, -0.5 * ay / cw, 0.5 * ax / cw, 0.0) if cw > 1e-6 else (0.0, 1.0, 0.0, 0.0)
        q = multiply_tuples(c, self.q_incl)
        qn = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        self.q_incl = (q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn)
        self._correct_variance(dt, ax, ay)
        if self.aiding.online_bias:
            self._bias_step(dt, ax, ay, q_g, at_rest, gyro_lp)

    def _bias_step(self, dt, ax, ay, q_g, at_rest, gyro_lp):
        b = self.bias_kf.b
        r = _matrix(multiply_tuples(self.q_incl, q_g))  # body -> levelled
        rb = [r[0] * b[0] + r[1] * b[1] + r[2] * b[2], r[3] * b[0] + r[4] * b[1] + r[5] * b[2]]
        R = self._R_lp.step(r, dt)
        rb = self._Rb_lp.step(rb, dt)
        if dt <= 0.0:
            self.bias_kf.update(dt, None, None, False)
            return
        if at_rest:
            g = gyro_lp
            self.bias_kf.update(dt, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
                                (g[0] - b[0], g[1] - b[1], g[2] - b[2]), True)
            return
        # -w_corr + lp(R b) - lp(R) b, with w_corr = (-ay, ax, 0) / dt (small-angle rate)
        H = ((R[0], R[1], R[2]), (R[3], R[4], R[5]), (R[6], R[7], R[8]))
        e = (ay / dt + rb[0] - (R[0] * b[0] + R[1] * b[1] + R[2] * b[2]),
             -ax / dt + rb[1] - (R[3] * b[0] + R[4] * b[1] + R[5] * b[2]),
             -(R[6] * b[0] + R[7] * b[1] + R[8] * b[2]))
        self.bias_kf.update(dt, H, e, False)

    def _apply_mags(self, t_at):
        # every queued sample stamped up to IMU stamp t_at (before a step: late ones, up to the
        # previous stamp; after it: up to the new one), levelled with the state at its stamp
        mags = self._mags
        while mags and mags[0][0] <= t_at:
            s, m = mags.popleft()
            if t_at - s > self.aiding.mag_max_age * 1e9:
                self.counts['mag_stale'] += 1
                self._mag_stamp = s
                continue
            dt = 0.0 if self._mag_stamp is None else (s - self._mag_stamp) * 1e-9
            self._mag_stamp = s
            self._mag_step(s, m, dt)

    def _mag_step(self, s, m, dt):
        q6, g_norm = self._state_at(s)
        w, x, y, z = q6
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))    # the body's, levelled
        g = self.mag
        was = g.wrong_axes
        g.update(rotate_tuple(q6, m), dt, g_norm, yaw)
        if g.wrong_axes:
            self.counts['mag_wrong_axes'] += 1
            if not was:                   # the heading came from misread fields: not known
                self._P_head = max(self._P_head, _P_HEAD0)
        elif g.rejected:
            self.counts['mag_rejected'] += 1
        else:
            self.counts['mag_applied'] += 1
            self._heading_found = True
            self._correct_heading(dt)
            self._heading_bias(q6, dt, g_norm)
        self.q = self._compose()

    def _heading_bias(self, q6, dt, gyro_lp_norm):
        # The vertical gyro bias, which gravity cannot see, from the heading the field keeps
        # taking back: the integral term of a PI loop on the heading (the correction is its
        # proportional term, gain 1/mag_time_constant), so that a constant vertical bias leaves
        # no lasting heading error. Gain 1/mag_bias_time_constant^2 per second of disagreement:
        # s^2 + s/mag_time_constant + 1/T^2, natural time constant T = mag_bias_time_constant and
        # damping T / (2 mag_time_constant), 0.5 with the defaults. Not during the
        # fast start (the first heading is being found), nor from a field the reference calls
        # disturbed (after mag_max_rejection_time it is used again, but not learned from), nor
        # before a quarter turn has found the field's axes the IMU's (mag_heading's axes check:
        # the loop would otherwise learn the turn of a field in wrong axes as bias and hide it), nor at
        # rest, where the rest detector measures the whole bias itself; only turning between
        # AXES_MIN_RATE and HEADING_BIAS_MAX_RATE: faster, the disagreement is mostly the tilt
        # error under the dip (the BROAD trials' fast motions); a slow turn is where it is needed.
        # The disagreement is clipped to HEADING_BIAS_CLIP: a bias makes it grow slowly, where the
        # fields of a disturbance's first instants, before it is detected, jump far off.
        T = self.aiding.mag_bias_time_constant
        g = self.mag
        if not (T > 0.0 and dt > 0.0) or not self.aiding.online_bias or self.rest.at_rest or g.k_init != 0.0 or (
                not g.axes_ok) or (g.disturbed and g.ref_norm != 0.0) or not (
                mh.AXES_MIN_RATE <= gyro_lp_norm < HEADING_BIAS_MAX_RATE):
            return
        # the levelled frame's down axis in body axes (the last row of R(body -> levelled)): the
        # axis whose bias turns the heading
        d = _matrix(q6)[6:]
        # the gain in proportion to what is not yet known of the bias about it (its variance
        # against the prior's), as a Kalman gain would be: after a rest has measured the bias the
        # field's disagreement, mostly magnetic error then, moves it little
        P = self.bias_kf.P
        pv = (d[0] * (P[0][0] * d[0] + P[0][1] * d[1] + P[0][2] * d[2])
              + d[1] * (P[1][0] * d[0] + P[1][1] * d[1] + P[1][2] * d[2])
              + d[2] * (P[2][0] * d[0] + P[2][1] * d[1] + P[2][2] * d[2]))
        s0 = self.bias_kf.sigma_init
        e = min(max(g.last_disagreement, -HEADING_BIAS_CLIP), HEADING_BIAS_CLIP)
        step = -e * dt / (T * T) * min(pv / (s0 * s0), 1.0)
        c = self.bias_kf.clip
        b = self.bias_kf.b
        for i in range(3):
            b[i] = min(max(b[i] + step * d[i], -c), c)

    # -- uncertainty ------------------------------------------------------------------------

    def _grow(self, dt):
        # gyro-only growth over dt: the bias uncertainty integrates into the attitude
        P = self.bias_kf.P
        sh = P[0][0] + P[1][1]
        self._P_incl += 0.5 * sh * dt * dt + 2.0 * math.sqrt(0.5 * sh * self._P_incl) * dt
        self._P_head += P[2][2] * dt * dt + 2.0 * math.sqrt(P[2][2] * self._P_head) * dt

    def _correct_variance(self, dt, ax, ay):
        a = self.aiding
        floor = (a.accel_stddev_floor_deg * _D2R) ** 2
        k = 1.0 - math.exp(-dt / a.accel_time_constant) if dt > 0.0 else 0.0
        if self._acc_lp.s0 is None:
            k = 1.0 / max(self._acc_lp.count, 1)
        self._P_incl += k * (floor - self._P_incl)

    def _correct_heading(self, dt):
        a = self.aiding
        floor = (a.mag_stddev_floor_deg * _D2R) ** 2
        k = 1.0 - math.exp(-dt / a.mag_time_constant) if dt > 0.0 else 1.0
        if self.mag.k_init:
            k = max(k, self.mag.k_init)
        self._P_head += k * (floor - self._P_head)

    @property
    def inclination_stddev(self):
        """1-sigma of the roll/pitch error (rad)."""
        k = self._k
        return math.sqrt(self._P_incl) if k is None else k.inclination_stddev

    @property
    def heading_stddev(self):
        """1-sigma of the heading error (rad)."""
        k = self._k
        return math.sqrt(self._P_head) if k is None else k.heading_stddev

    @property
    def heading_offset(self):
        """The heading correction ``delta`` (rad, about down) in force."""
        k = self._k
        return self.mag.delta if k is None else k.delta

    @property
    def mag_received(self):
        """A magnetometer sample was queued since the start."""
        k = self._k
        return self._mag_received if k is None else k.mag_received

    # -- outputs ----------------------------------------------------------------------------

    def _compose(self):
        q = multiply_tuples(self.q_incl, self.it.q_at_stamp)
        d = self.mag.delta
        if d:
            q = multiply_tuples((math.cos(0.5 * d), 0.0, 0.0, math.sin(0.5 * d)), q)
        return q

    @property
    def q_at_stamp(self):
        """``q_frd_ned`` at the last accepted stamp."""
        k = self._k
        if k is not None:
            return k.q
        return self.q if self.on else self.it.q_at_stamp

    # the integrator's state, read through (attrgetter: as fast as the attribute)
    stamp_ns = property(attrgetter('it.stamp_ns'), doc='Stamp of the last accepted sample (ns).')
    angular_velocity = property(attrgetter('it.angular_velocity'), doc='Latest bias-corrected body rate (rad/s, frd).')
    initialized = property(attrgetter('it.initialized'), doc="The integrator's rest period is over.")
    last_message = property(attrgetter('it.last_message'), doc="The integrator's last event message.")
    rejected = property(attrgetter('it.rejected'), doc='Total rejected IMU samples (every reason).')
    last_dt = property(attrgetter('it.last_dt'), doc="The integrator's last step (s).")

    @property
    def bias(self):
        """The bias in use (rad/s, frd); ``gyro_bias``."""
        return self.gyro_bias

    @property
    def gyro_bias(self):
        """The bias in use (rad/s, frd)."""
        if self.on and self.aiding.online_bias:
            return tuple(self.bias_kf.b) if self._k is None else self._k.bias
        return tuple(self.it.bias)


def _conj(q):
    return (q[0], -q[1], -q[2], -q[3])


def _matrix(q):
    # rows of R(q) (maps the frame's coordinates into the parent's), flattened
    w, x, y, z = q
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
