# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Attitude propagation: stamped body-rate samples (p, q, r in rad/s, frd) -> ``q_frd_ned``.

``AttitudeIntegrator`` is the one code path the node and the bag tools share. Each call to
``update`` either accepts a sample (and advances the attitude to its stamp) or rejects it
with a reason; a rejected sample never changes the attitude. Counts by reason are in
``counts``. Methods (``IntegratorConfig.integrator``):

- ``magnus6`` (default): causal 6th-order Magnus step on the quintic rate through the last six
  samples (``core.attitude.magnus``); ``magnus4``: the same on the cubic through four. Both handle
  coning and fall back to fewer samples where the stamps are unevenly spaced.
- ``exp``: exact exponential step with the previous rate held over dt (zero-order hold).
- ``rk4``: classical RK4 on q' = 1/2 q (x) w, w linear between samples, renormalised.
- ``euler``: first-order q += 1/2 q (x) w dt, renormalised.
- ``dcm``: first-order R_frd_ned += -~w R_frd_ned dt, Gram-Schmidt every N steps (deck).
- ``euler_angles``: first-order Euler-rate kinematics; inside the gimbal-lock band it steps
  the quaternion instead (counted as ``euler_angles_switched``) and resumes after.

``rate_model`` says what a sample is: ``instantaneous`` (the rate at its stamp) or ``average``
(the mean rate over the interval since the previous sample, as delta-angle IMUs deliver it).
Under ``average`` every method integrates the increments: ``exp`` is then the exact step of
the increment, and the Magnus methods interpolate the accumulated angle exactly.
``gyro_time_offset`` (s) is added to every stamp: the attitude after a sample holds at
stamp + offset, and ``q_at_stamp`` moves it back to the stamp with the latest rate.
"""
from dataclasses import dataclass, field, fields
import math

from . import magnus
from .._native import kernels
from ..config.schema import (AUTO_RATE_MODEL, config_fields, field_default as _d, initial_attitude_set, PARAMETERS,
                             validate_fields)
from ..errors import ConfigError, InvalidInputError, StationarityError
from ..geometry.checks import QUATERNION_NORM_TOLERANCE
from ..geometry.euler import (euler321_from_quaternion, euler321_rates, EULER_RATE_MIN_COS_PITCH,
                              quaternion_from_euler321)
from ..geometry.kinematics import body_rate_relative_to_ned
from ..geometry.quaternion import exp_coefficients, matrix_from_quaternion, quaternion_from_matrix

METHODS = PARAMETERS['integrator'].choices
#: The Magnus methods: rate coefficients of the full window, Gauss points of the step.
POLY_METHODS = {'magnus4': (4, 2), 'magnus6': (6, 3)}
#: What IntegratorConfig takes: the schema's rate models with 'auto' resolved (config.resolve).
RATE_MODELS = tuple(m for m in PARAMETERS['rate_model'].choices if m != 'auto')
INITIAL_SOURCES = PARAMETERS['initial_attitude_source'].choices
#: Rejection reasons, in the order they are checked.
REJECT_REASONS = ('no_rates', 'non_finite', 'zero_stamp', 'duplicate_stamp', 'backwards_stamp',
                  'saturated')
#: Events that are not rejections.
EVENTS = ('time_jump_reset', 'gap_restart', 'moving_start', 'euler_angles_switched')
#: What ``update`` returns for an accepted sample: the statuses the node publishes on.
ACCEPTED_STATUSES = ('accepted', 'initializing', 'time_jump_reset', 'gap_restart')
#: What the aiding (aiding.AttitudeFilter) returns for a sample it integrated but holds back:
#: with ``gravity_mag`` and the heading from the data, until the first field is used.
HELD_STATUSES = ('awaiting_heading',)
#: Every status ``update`` returns (the aiding's too); ``run`` reports them as indices into this tuple.
STATUSES = ACCEPTED_STATUSES + REJECT_REASONS + HELD_STATUSES


@dataclass(frozen=True)
# rate_model's default: auto, as resolved for the default correction
@config_fields('integrator', rate_model=AUTO_RATE_MODEL[_d('correction')])
class IntegratorConfig:
    """Every integrator option; the names, defaults, units and ranges are the ROS parameters'
    (config/schema.py, docs/parameters.md), checked as the node checks them.

    ``rate_model`` takes a resolved model only (``auto`` is resolved by ``config.resolve``).
    ``initial_attitude_source: auto`` takes the quaternion when ``initial_quaternion`` is set
    (not the identity), else the Euler angles; a source that would ignore a set value is
    refused, naming both parameters.
    """

    def __post_init__(self):
        """Validate every field (schema.validate); raise ConfigError naming the offending one."""
        validate_fields(self)

        def bad(name, why):
            raise ConfigError(f'integrator parameter {name!r} = {getattr(self, name)!r}: {why}')
        if self.rate_model not in RATE_MODELS:
            bad('rate_model', f'choose one of {", ".join(RATE_MODELS)} (auto is resolved by config.resolve)')
        qn = math.sqrt(sum(x * x for x in self.initial_quaternion))
        if abs(qn - 1.0) > QUATERNION_NORM_TOLERANCE:
            bad('initial_quaternion', f'norm {qn:.6g} is not within {QUATERNION_NORM_TOLERANCE:g} of 1')
        object.__setattr__(self, 'initial_attitude_source', self._resolve_source())
        if self.initial_attitude_source == 'accelerometer' and self.leveling_duration <= 0.0:
            bad('leveling_duration', 'must be > 0 when levelling from the accelerometer')

    def _resolve_source(self):
        """``auto`` resolved, and a set value that the source would ignore refused."""
        src = self.initial_attitude_source
        given = initial_attitude_set(vars(self))
        q_set = 'initial_quaternion' in given
        e_set = 'initial_euler_deg' in given
        rp_set = self.initial_euler_deg[:2] != _d('initial_euler_deg')[:2]
        if src == 'auto':
            if q_set and e_set:
                raise ConfigError('initial_quaternion and initial_euler_deg are both set: give '
                                  'one of them (or initial_attitude_source to choose)')
            return 'quaternion' if q_set else 'euler'
        if src == 'euler' and q_set:
            raise ConfigError("initial_quaternion is set but initial_attitude_source is 'euler', "
                              "which ignores it: set initial_attitude_source to 'quaternion' (or "
                              "'auto'), or remove initial_quaternion")
        if src == 'quaternion' and e_set:
            raise ConfigError('initial_euler_deg is set but initial_attitude_source is '
                              "'quaternion', which ignores it: remove one of them")
        if src == 'accelerometer' and (q_set or rp_set):
            raise ConfigError("initial_attitude_source is 'accelerometer', which levels roll and "
                              'pitch from the accelerometer and takes only the yaw of '
                              'initial_euler_deg: initial_quaternion and the roll/pitch of '
                              'initial_euler_deg would be ignored')
        return src

    @classmethod
    def from_dict(cls, d):
        """Build from a parameter dict (unknown keys ignored, so node params can be passed)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: (tuple(v) if isinstance(v, (list, tuple)) or hasattr(v, 'tolist') else v)
                      for k, v in d.items() if k in names})

    def initial_q(self):
        """The configured initial ``q_frd_ned`` (from Euler degrees or the quaternion)."""
        if self.initial_attitude_source == 'quaternion':
            w, x, y, z = self.initial_quaternion
            n = math.sqrt(w * w + x * x + y * y + z * z)
            return (w / n, x / n, y / n, z / n)
        r, p, y = (math.radians(a) for a in self.initial_euler_deg)
        return quaternion_from_euler321(r, p, y)


def level_from_accel(f_frd, yaw=0.0):
    """``q_frd_ned`` levelled from a mean specific force (m/s^2, frd, +g up at rest).

    At rest ``f_frd = R_frd_ned (0, 0, -g)``: roll = atan2(-fy, -fz),
    pitch = atan2(fx, hypot(fy, fz)); yaw (rad) is given.
    """
    fx, fy, fz = f_frd
    if not math.hypot(fx, fy, fz) > 1.0:
        raise InvalidInputError(f'level_from_accel: specific force {f_frd!r} is too small to '
                                'level from (need |f| > 1 m/s^2)')
    return quaternion_from_euler321(math.atan2(-fy, -fz), math.atan2(fx, math.hypot(fy, fz)), yaw)


@dataclass
class _Rest:
    """Running sums over the initial rest period (bias and levelling)."""

    t0: int = 0
    n: int = 0
    s: list = field(default_factory=lambda: [0.0] * 3)
    s2: list = field(default_factory=lambda: [0.0] * 3)
    na: int = 0
    a: list = field(default_factory=lambda: [0.0] * 3)


class _PyIntegratorBase:
    """The per-sample hot path in Python; ``_kernels.IntegratorBase`` is its compiled twin."""

    def update(self, stamp_ns, rate, accel=None, rates_valid=True):
        """Feed one sample: stamp (int ns), body rate (p, q, r) rad/s, optional specific force.

        Returns ``'accepted'``, ``'initializing'`` (accepted, rest period running),
        ``'time_jump_reset'`` / ``'gap_restart'`` (accepted as a new start), or the
        rejection reason (one of ``REJECT_REASONS``).
        """
        if type(stamp_ns) is not int:          # numpy integers: plain ints in the state, as in C
            stamp_ns = int(stamp_ns)
        last = self.stamp_ns
        if rates_valid is True and last is not None and self._fast and self.initialized:
            # Hot path: a good sample in order. NaN, inf and saturation all fail the chained
            # comparisons and fall through to the full classification below.
            wx, wy, wz = rate
            mr = self._max_rate
            d = stamp_ns - last
            hist = self._hist
            if (0 < d <= self._max_dt_ns and -mr <= wx <= mr and -mr <= wy <= mr and -mr <= wz <= mr
                    and hist):
                b = self.bias                      # float(): plain floats in the state, as in C
                wx = float(wx) - b[0]
                wy = float(wy) - b[1]
                wz = float(wz) - b[2]
                dt = d * 1e-9
                if self._method == 'exp':          # inlined: the cheapest step, no call
                    prev = hist[-1]
                    hist[-1] = ((stamp_ns - self._epoch_ns) * 1e-9, wx, wy, wz)
                    if self._average:
                        self.q = _q_times_exp(self.q, wx * dt, wy * dt, wz * dt)
                    else:
                        self.q = _q_times_exp(self.q, prev[1] * dt, prev[2] * dt, prev[3] * dt)
                else:
                    self._step(stamp_ns, dt, wx, wy, wz)
                self.stamp_ns = stamp_ns
                self.last_dt = dt
                self.counts['accepted'] += 1
                return 'accepted'
        return self._update_slow(stamp_ns, rate, accel, rates_valid)

    def _run_batch(self, stamps, rates, accel, valid, q_out, w_out, code_out, codes):
        # The compiled twin loops in C; both call update() per sample, so the rules are one.
        for k in range(len(stamps)):
            st = self.update(int(stamps[k]), tuple(float(x) for x in rates[k]),
                             None if accel is None else tuple(float(x) for x in accel[k]),
                             True if valid is None else bool(valid[k]))
            code_out[k] = codes[st]
            q_out[k] = self.q_at_stamp
            w_out[k] = self.angular_velocity


STATUS_CODE = {s: i for i, s in enumerate(STATUSES)}


class _IntegratorLogic:
    """Everything of AttitudeIntegrator but the hot path of ``update`` (a base supplies it)."""

    def __init__(self, config=None):
        """Create with an ``IntegratorConfig`` (defaults when None)."""
        self.config = config if config is not None else IntegratorConfig()
        self.counts = dict.fromkeys(('accepted',) + REJECT_REASONS + EVENTS, 0)
        self.last_message = ''
        self._configure()
        self.reset()

    def _configure(self):
        c = self.config
        self._method = c.integrator
        self._poly = POLY_METHODS.get(c.integrator)
        self._average = c.rate_model == 'average'
        self._offset_ns = int(round(c.gyro_time_offset * 1e9))
        self._lat = math.radians(c.latitude_deg)
        self._cdt = c.constant_dt
        self._max_dt_ns = c.max_dt * 1e9
        self._jump_ns = c.time_jump_threshold * 1e9
        self._max_rate = c.max_rate
        self._bias_window_ns = c.bias_estimation_duration * 1e9
        self._level_window_ns = (c.leveling_duration * 1e9
                                 if c.initial_attitude_source == 'accelerometer' else 0.0)
        self._init_window_ns = max(self._bias_window_ns, self._level_window_ns)
        self._ortho_every = int(c.dcm_orthonormalize_every)
        self._fast = (c.integrator in ('exp', 'magnus4', 'magnus6') and not c.earth_rate
                      and c.constant_dt == 0.0)

    def reset(self, q_frd_ned=None):
        """Back to the initial attitude (or ``q_frd_ned``) with no history; bias re-estimated."""
        c = self.config
        self.q = tuple(map(float, q_frd_ned if q_frd_ned is not None else c.initial_q()))
        self.bias = tuple(map(float, c.gyro_bias))
        self.stamp_ns = None         # stamp of the last accepted sample
        self.last_dt = 0.0
        self._epoch_ns = 0           # node times are (stamp - epoch) s: small, so exact enough
        self._hist = []              # recent (t_s, wx, wy, wz) bias-corrected rates
        self._q_start = None         # attitude at _hist[0] while a Magnus start-up re-integrates
        self._R = None               # DCM state for 'dcm'
        self._eul = None             # Euler-angle state for 'euler_angles'
        self._steps = 0
        self._attitude_set = False   # set_attitude since the reset: levelling must not undo it
        self._rest = _Rest() if self._init_window_ns > 0.0 else None
        self.initialized = self._rest is None

    def set_attitude(self, q_frd_ned):
        """Make ``q_frd_ned`` the attitude at the last stamp (the set-attitude service).

        Bias, stamps and a running rest period go on; the set holds (the Magnus start-up and
        accelerometer levelling do not overwrite it) and integration continues from it.
        """
        self._set_output(tuple(map(float, q_frd_ned)))
        self._restart_window()
        self._attitude_set = True

    def reconfigure(self, config):
        """Apply a new ``IntegratorConfig`` mid-stream, continuing from the current attitude.

        The attitude at the last stamp, the stamps, the counts and an estimated bias carry
        over (``gyro_bias`` applies when it changed); the step window restarts at the last
        sample, so the new method takes over without a jump. A running rest period restarts
        under the new settings; a finished one is not repeated.
        """
        old = self.config
        q_out = self.q_at_stamp
        self.config = config
        self._configure()
        self._set_output(q_out)
        if config.gyro_bias != old.gyro_bias:
            self.bias = tuple(map(float, config.gyro_bias))
        if not self.initialized:
            self._rest = _Rest() if self._init_window_ns > 0.0 else None
            self.initialized = self._rest is None
            self._hist = []
        if self._hist and self.stamp_ns is not None:
            _, wx, wy, wz = self._hist[-1]
            self._hist = [((self.stamp_ns - self._epoch_ns) * 1e-9, wx, wy, wz)]
        self._restart_window()

    def _restart_window(self):
        # The step window starts again at the last sample (its rate stays the held one).
        self._hist = self._hist[-1:]
        self._q_start = None
        self._R = None
        self._eul = None

    def _set_output(self, q_out):
        # The state that gives q_at_stamp == q_out (the state holds at stamp + offset).
        if self._offset_ns and self._hist:
            d = self._offset_ns * 1e-9
            _, wx, wy, wz = self._hist[-1]
            q_out = _q_times_exp(q_out, wx * d, wy * d, wz * d)
        self.q = q_out

    # -- the per-sample path --------------------------------------------------------------

    def _update_slow(self, stamp_ns, rate, accel=None, rates_valid=True):
        # The full classification of one sample (update's hot path declined it).
        if type(stamp_ns) is not int:
            stamp_ns = int(stamp_ns)
        last = self.stamp_ns
        counts = self.counts
        if not rates_valid:
            counts['no_rates'] += 1
            return 'no_rates'
        wx, wy, wz = rate
        if not abs(wx) + abs(wy) + abs(wz) < math.inf:
            counts['non_finite'] += 1
            return 'non_finite'
        # plain floats from here on (numpy scalars sum differently in Python >= 3.12's sum())
        wx, wy, wz = float(wx), float(wy), float(wz)
        if stamp_ns <= 0:
            counts['zero_stamp'] += 1
            return 'zero_stamp'
        event = None
        if last is not None:
            if stamp_ns == last:
                counts['duplicate_stamp'] += 1
                return 'duplicate_stamp'
            if stamp_ns < last:
                if last - stamp_ns <= self._jump_ns:
                    counts['backwards_stamp'] += 1
                    return 'backwards_stamp'
                self.reset()
                counts['time_jump_reset'] += 1
                self.last_message = (f'time jumped back {(last - stamp_ns) * 1e-9:.3f} s: reset to '
                                     'the initial attitude')
                event = 'time_jump_reset'
                last = None
        mr = self._max_rate
        if abs(wx) > mr or abs(wy) > mr or abs(wz) > mr:
            counts['saturated'] += 1
            return 'saturated'
        if last is not None and stamp_ns - last > self._max_dt_ns and self._cdt == 0.0:
            counts['gap_restart'] += 1
            self.last_message = (f'gap of {(stamp_ns - last) * 1e-9:.3f} s > max_dt: integration '
                                 'restarted at this sample')
            self._hist = []
            event = 'gap_restart'
            last = None
        counts['accepted'] += 1
        if not self.initialized:
            self.stamp_ns = stamp_ns
            status = self._rest_sample(stamp_ns, wx, wy, wz, accel)
            return event or status
        b = self.bias
        wx -= b[0]
        wy -= b[1]
        wz -= b[2]
        if self.config.earth_rate:
            wx, wy, wz = body_rate_relative_to_ned((wx, wy, wz), self.q, self._lat)
        if last is None or not self._hist:
            self._start_history(stamp_ns, wx, wy, wz)
            return event or 'accepted'
        dt = self._cdt if self._cdt > 0.0 else (stamp_ns - last) * 1e-9
        self._step(stamp_ns, dt, wx, wy, wz)
        self.stamp_ns = stamp_ns
        self.last_dt = dt
        return event or 'accepted'

    def _start_history(self, stamp_ns, wx, wy, wz):
        # The first node of a (re)start: nothing to integrate yet.
        self.stamp_ns = stamp_ns
        self._epoch_ns = stamp_ns
        self._hist = [(0.0, wx, wy, wz)]
        self._q_start = None
        self.last_dt = 0.0

    def _rest_sample(self, stamp_ns, wx, wy, wz, accel):
        r = self._rest
        if r.n == 0:
            r.t0 = stamp_ns
        r.n += 1
        for i, w in enumerate((wx, wy, wz)):
            r.s[i] += w
            r.s2[i] += w * w
        if accel is not None and all(math.isfinite(a) for a in accel):
            r.na += 1
            for i in range(3):
                r.a[i] += accel[i]
        if stamp_ns - r.t0 < self._init_window_ns:
            return 'initializing'
        return self._finish_rest(stamp_ns, wx, wy, wz)

    def _finish_rest(self, stamp_ns, wx, wy, wz):
        c = self.config
        r = self._rest
        mean = [s / r.n for s in r.s]
        std = [math.sqrt(max(s2 / r.n - m * m, 0.0)) for s2, m in zip(r.s2, mean)]
        if self._bias_window_ns > 0.0:
            if max(std) > c.stationarity_max_std or r.n < 2:
                msg = (f'moving start: gyro std over the {c.bias_estimation_duration:g} s rest '
                       f'period is {max(std):.4g} rad/s > stationarity_max_std '
                       f'{c.stationarity_max_std:g} rad/s; keep the IMU still at start or set '
                       'bias_estimation_duration to 0')
                self.counts['moving_start'] += 1
                self.last_message = msg
                if c.moving_start == 'raise':
                    raise StationarityError(msg)
                self._rest = _Rest()
                return 'initializing'
            self.bias = tuple(mean)
        if c.initial_attitude_source == 'accelerometer' and not self._attitude_set:
            if r.na == 0:
                raise StationarityError('initial_attitude_source is accelerometer but no '
                                        'finite accelerometer samples arrived in the rest period')
            yaw = math.radians(c.initial_euler_deg[2])
            self.q = tuple(map(float, level_from_accel([a / r.na for a in r.a], yaw)))
        self.initialized = True
        self._rest = None
        # The last rest sample is the first integration node.
        b = self.bias
        w = (wx - b[0], wy - b[1], wz - b[2])
        if c.earth_rate:
            w = body_rate_relative_to_ned(w, self.q, self._lat)
        self._start_history(stamp_ns, w[0], w[1], w[2])
        return 'accepted'

    def _step(self, stamp_ns, dt, wx, wy, wz):
        hist = self._hist
        t = (stamp_ns - self._epoch_ns) * 1e-9 if self._cdt == 0.0 else hist[-1][0] + dt
        if self._poly is not None:
            k, g = self._poly
            avg = self._average
            hist.append((t, wx, wy, wz))
            if len(hist) > (k + 1 if avg else k):
                del hist[0]
                phi = magnus.step(hist, magnus.usable_window(hist, k, avg), avg, g)
                self.q = _q_times_exp(self.q, phi[0], phi[1], phi[2])
            else:
                self._magnus_startup(k, g, avg)
            return
        _, px, py, pz = hist[-1]          # instantaneous: the previous rate, held over dt
        hist[-1] = (t, wx, wy, wz)
        if self._average:                 # the sample is the mean over this interval
            px, py, pz = wx, wy, wz
        m = self._method
        if m == 'exp':
            self.q = _q_times_exp(self.q, px * dt, py * dt, pz * dt)
        elif m == 'rk4':
            self.q = _rk4(self.q, (px, py, pz), (wx, wy, wz), dt)   # equal under average
        elif m == 'euler':
            w, x, y, z = self.q
            h = 0.5 * dt
            q = (w - h * (x * px + y * py + z * pz), x + h * (w * px + y * pz - z * py),
                 y + h * (w * py - x * pz + z * px), z + h * (w * pz + x * py - y * px))
            n = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
            self.q = (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
        elif m == 'dcm':
            self._dcm_step(px, py, pz, dt)
        else:
            self._euler_angles_step(px, py, pz, dt)

    def _magnus_startup(self, k, g, avg):
        # Fewer samples than the full window: while they are evenly spaced, re-integrate every
        # interval from the first node with the polynomial through all of them, so the first
        # steps are of the method's order too; otherwise plain steps on what the rule allows.
        hist = self._hist
        n = len(hist)
        if n == 2:
            self._q_start = self.q
        if self._q_start is not None:
            kk = n - 1 if avg else n
            if magnus.usable_window(hist, kk, avg) == kk:
                q = self._q_start
                for e in range(1, n):
                    phi = magnus.step(hist, kk, avg, g, e)
                    q = _q_times_exp(q, phi[0], phi[1], phi[2])
                self.q = q
                return
            self._q_start = None
        phi = magnus.step(hist, magnus.usable_window(hist, k, avg), avg, g)
        self.q = _q_times_exp(self.q, phi[0], phi[1], phi[2])

    def _dcm_step(self, px, py, pz, dt):
        # R_frd_ned rows; dR = -~w R dt, then Gram-Schmidt on the rows every N steps.
        if self._R is None:
            M = matrix_from_quaternion(self.q)                     # R_ned_frd
            self._R = tuple(tuple(M[j][i] for j in range(3)) for i in range(3))
        (a, b, c), (d, e, f), (g, h, i) = self._R
        self._R = ((a - (-pz * d + py * g) * dt, b - (-pz * e + py * h) * dt, c - (-pz * f + py * i) * dt),
                   (d - (pz * a - px * g) * dt, e - (pz * b - px * h) * dt, f - (pz * c - px * i) * dt),
                   (g - (-py * a + px * d) * dt, h - (-py * b + px * e) * dt, i - (-py * c + px * f) * dt))
        self._steps += 1
        if self._steps % self._ortho_every == 0:
            self._R = _gram_schmidt_rows(self._R)
        R = self._R
        self.q = quaternion_from_matrix(((R[0][0], R[1][0], R[2][0]), (R[0][1], R[1][1], R[2][1]),
                                         (R[0][2], R[1][2], R[2][2])), check=False)

    def _euler_angles_step(self, px, py, pz, dt):
        if self._eul is None:
            self._eul = euler321_from_quaternion(self.q)
        roll, pitch, yaw = self._eul
        if abs(math.cos(pitch)) < 10.0 * EULER_RATE_MIN_COS_PITCH:
            self.counts['euler_angles_switched'] += 1
            self.last_message = ('euler_angles: pitch within the gimbal-lock band; stepping the '
                                 'quaternion there instead')
            self.q = _q_times_exp(self.q, px * dt, py * dt, pz * dt)
            self._eul = euler321_from_quaternion(self.q)
            return
        dr, dp, dy = euler321_rates(roll, pitch, px, py, pz)
        self._eul = (roll + dr * dt, pitch + dp * dt, yaw + dy * dt)
        self.q = quaternion_from_euler321(*self._eul)

    # -- batch ----------------------------------------------------------------------------

    def run(self, stamps_ns, rates, accel=None, rates_valid=None):
        """Feed whole arrays; returns ``(q, w, codes)``, as ``update`` sample by sample gives them.

        ``stamps_ns`` (N,) int64 ns, ``rates`` (N, 3) rad/s frd, ``accel`` (N, 3) m/s^2 or None,
        ``rates_valid`` (N,) bool or None. ``q`` (N, 4): ``q_at_stamp`` after each sample
        (unchanged by a rejected one); ``w`` (N, 3): ``angular_velocity`` after it; ``codes``
        (N,) int8 indices into ``STATUSES``. The compiled twin runs the loop in C (the slow
        cases call back into Python).
        """
        import numpy as np
        stamps = np.ascontiguousarray(stamps_ns, dtype=np.int64)
        w = np.ascontiguousarray(rates, dtype=float)
        n = len(stamps)
        if w.shape != (n, 3):
            raise InvalidInputError(f'run: rates must have shape ({n}, 3), got {w.shape}')
        a = None if accel is None else np.ascontiguousarray(accel, dtype=float)
        if a is not None and a.shape != (n, 3):
            raise InvalidInputError(f'run: accel must have shape ({n}, 3), got {a.shape}')
        v = None if rates_valid is None else np.ascontiguousarray(rates_valid, dtype=np.uint8)
        if v is not None and v.shape != (n,):
            raise InvalidInputError(f'run: rates_valid must have shape ({n},), got {v.shape}')
        q = np.empty((n, 4))
        w_out = np.empty((n, 3))
        codes = np.empty(n, dtype=np.int8)
        self._run_batch(stamps, w, a, v, q, w_out, codes, STATUS_CODE)
        return q, w_out, codes

    # -- introspection --------------------------------------------------------------------

    @property
    def q_at_stamp(self):
        """``q_frd_ned`` at the last accepted stamp: the state moved back by ``gyro_time_offset``
        with the latest rate (the state itself holds at stamp + offset)."""
        if not self._offset_ns or not self._hist:
            return self.q
        d = -self._offset_ns * 1e-9
        _, wx, wy, wz = self._hist[-1]
        return _q_times_exp(self.q, wx * d, wy * d, wz * d)

    @property
    def euler321(self):
        """(roll, pitch, yaw) rad of ``q_at_stamp``."""
        return euler321_from_quaternion(self.q_at_stamp)

    @property
    def rejected(self):
        """Total rejected samples (every reason)."""
        return sum(self.counts[k] for k in REJECT_REASONS)

    @property
    def angular_velocity(self):
        """Latest bias-corrected body rate ``w_frd_ned`` (rad/s, frd), (0, 0, 0) before any."""
        return tuple(self._hist[-1][1:]) if self._hist else (0.0, 0.0, 0.0)


class AttitudeIntegrator(_IntegratorLogic, kernels.IntegratorBase if kernels else _PyIntegratorBase):
    """Stateful propagator of ``q_frd_ned`` from stamped gyro samples (see module doc).

    ``update(stamp_ns, rate, accel=None, rates_valid=True)`` feeds one sample: stamp (int ns),
    body rate (p, q, r) rad/s in frd, optional specific force (m/s^2, frd) for levelling. It
    returns ``'accepted'``, ``'initializing'`` (accepted, rest period running),
    ``'time_jump_reset'`` / ``'gap_restart'`` (accepted as a new start), or the rejection
    reason (one of ``REJECT_REASONS``). ``run`` feeds whole arrays through the same rules. A
    good sample in order takes the compiled hot path where ``_kernels`` is built, else the
    same steps in Python (``PurePythonIntegrator``).

    Not thread-safe by itself: the node guards it with a lock and publishes snapshots.
    """


class PurePythonIntegrator(_IntegratorLogic, _PyIntegratorBase):
    """``AttitudeIntegrator`` with its hot path in Python: the fallback and the tests' twin."""


def _q_times_exp(q, rx, ry, rz):
    """``q (x) exp(rv)`` for a rotation vector rv (rad), renormalised."""
    c, s = exp_coefficients(rx * rx + ry * ry + rz * rz)
    bx, by, bz = s * rx, s * ry, s * rz
    w, x, y, z = q
    nw = w * c - x * bx - y * by - z * bz
    nx = w * bx + x * c + y * bz - z * by
    ny = w * by - x * bz + y * c + z * bx
    nz = w * bz + x * by - y * bx + z * c
    n = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (nw * n, nx * n, ny * n, nz * n)


def _gram_schmidt_rows(R):
    """Gram-Schmidt on the rows of a 3x3 tuple (R_frd_ned's rows are frd axes in ned)."""
    r1, r2 = R[0], R[1]
    n1 = math.sqrt(r1[0] ** 2 + r1[1] ** 2 + r1[2] ** 2)
    r1 = (r1[0] / n1, r1[1] / n1, r1[2] / n1)
    d = r1[0] * r2[0] + r1[1] * r2[1] + r1[2] * r2[2]
    r2 = (r2[0] - d * r1[0], r2[1] - d * r1[1], r2[2] - d * r1[2])
    n2 = math.sqrt(r2[0] ** 2 + r2[1] ** 2 + r2[2] ** 2)
    r2 = (r2[0] / n2, r2[1] / n2, r2[2] / n2)
    r3 = (r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0])
    return (r1, r2, r3)


def _rk4(q, w0, w1, dt):
    """RK4 on q' = 1/2 q (x) w(t), w linear from w0 to w1 over dt; renormalised."""
    def f(qq, w):
        a, b, c, d = qq
        p, r, s = w
        return (0.5 * (-b * p - c * r - d * s), 0.5 * (a * p + c * s - d * r),
                0.5 * (a * r - b * s + d * p), 0.5 * (a * s + b * r - c * p))
    wm = (0.5 * (w0[0] + w1[0]), 0.5 * (w0[1] + w1[1]), 0.5 * (w0[2] + w1[2]))
    k1 = f(q, w0)
    k2 = f(tuple(q[i] + 0.5 * dt * k1[i] for i in range(4)), wm)
    k3 = f(tuple(q[i] + 0.5 * dt * k2[i] for i in range(4)), wm)
    k4 = f(tuple(q[i] + dt * k3[i] for i in range(4)), w1)
    out = [q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]
    n = math.sqrt(sum(c * c for c in out))
    return tuple(c / n for c in out)
