# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""An offline (acausal) attitude estimate of a whole recording: every sample's attitude from
the samples before and after it (frames-kin-replay --offline).

The steps, each over the whole recording (arrays in, arrays out):

1. the causal filter (``batch.filter_run``, the node's rules) forward in time, and again
   backward (stamps mirrored, rates negated, the same aiding but ``mag_bias_time_constant``,
   which is off in both passes): two gyro bias estimates that
   are nearly independent, the forward one good late, the backward one good early;
2. the bias as a function of time: the two fused with weights from the information each has
   gathered (VQF's offline mode also fuses a forward and a backward bias estimate: Laidig &
   Seel, Information Fusion 91, 2023), then smoothed;
3. the gyro re-integrated with that bias (``batch.propagate``, the integrator's own rules):
   a strapdown attitude ``q_frd_gyr`` whose error is a slowly varying rotation;
4. inclination: the specific force rotated into the strapdown frame and smoothed there with a
   zero-phase (two-sided) kernel, each sample turned so that the smoothed direction is up;
5. heading: the field levelled with that 6D attitude, samples whose norm or dip is off the
   recording's own median dropped, its horizontal direction smoothed the same way, and the
   attitude turned about down to the declination.

Zero-phase smoothing has no lag, so it can average over longer times than a causal filter
for the same drift. The result is acausal: an estimate of the truth for a recording, never
what a node could publish.
"""
from dataclasses import dataclass, replace
import math

import numpy as np

from .batch import filter_run, propagate
from .integrator import ACCEPTED_STATUSES
from ..errors import ConfigError, InvalidInputError
from ..geometry.quaternion import multiply_arrays, rotate_vector

__all__ = ['OfflineOptions', 'offline_run']

_SEGMENT_START = ('time_jump_reset', 'gap_restart')


@dataclass(frozen=True)
class OfflineOptions:
    """The smoother's time scales (s, 1-sigma of its zero-phase near-Gaussian kernels).

    ``bias_smoothing``: of the fused gyro bias; ``incl_smoothing``: of the specific-force
    direction in the strapdown frame (VQF's accelerometer time constant, 3 s: without lag the
    same window tracks the strapdown drift better); ``heading_smoothing``: of the levelled
    field's direction, much longer than a causal filter's: the two-pass bias keeps the heading
    from drifting, and magnetic errors that change with the attitude average out over it.
    """

    bias_smoothing: float = 5.0
    incl_smoothing: float = 3.0
    heading_smoothing: float = 30.0

    def __post_init__(self):
        """Every time scale a finite number >= 0 (ConfigError naming the field)."""
        for k, v in vars(self).items():
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and 0.0 <= v < math.inf):
                raise ConfigError(f'OfflineOptions.{k} = {v!r}: must be a finite number of seconds >= 0')


def offline_run(stamps_ns, rates, config, aiding, accel, rates_valid=None, mag_stamps=None, mag_fields=None,
                explicit_initial=False, initial_q=None, mag_before=None, options=None):
    """The offline estimate; arguments as ``batch.filter_run`` (``accel`` required), in frd.

    Returns ``(q, status, w, stddev, counts, bias)``, the first five as ``filter_run``'s:
    (N, 4) ``q_frd_ned``; (N,) statuses and the counts of the forward (causal) pass (run with
    ``mag_bias_time_constant`` 0), so that
    the same samples are accepted; (N, 3) ``w_frd_ned`` rad/s with the offline bias; (N, 2)
    inclination and heading 1-sigma (rad) of the forward and backward passes combined; and
    (N, 3) the offline gyro bias (rad/s, frd). Samples the forward pass did not accept keep
    its values. Raises ConfigError with correction ``none`` or ``earth_rate`` (the backward
    pass would see the Earth turn the other way), InvalidInputError without ``accel``.
    """
    opt = options or OfflineOptions()
    if aiding.correction == 'none':
        raise ConfigError("offline: needs correction 'gravity' or 'gravity_mag' (none has nothing to smooth)")
    if config.earth_rate:
        raise ConfigError('offline: earth_rate is not supported (the backward pass would reverse it)')
    if accel is None:
        raise InvalidInputError('offline: needs the specific force (accel)')
    # the causal heading loop's vertical bias (mag_bias_time_constant) is not taken: here the
    # heading comes from the field smoothed over the whole recording, and a bias learned from the
    # field's disagreement would carry its magnetic errors into the two-pass bias (on BROAD's
    # broad_11: 9D 0.44 deg without it, 0.66 with it)
    aiding = replace(aiding, mag_bias_time_constant=0.0)
    q, status, w, sd, counts = filter_run(stamps_ns, rates, config, aiding, accel=accel, rates_valid=rates_valid,
                                          mag_stamps=mag_stamps, mag_fields=mag_fields,
                                          explicit_initial=explicit_initial, initial_q=initial_q,
                                          mag_before=mag_before)
    st = np.asarray(stamps_ns, dtype=np.int64)
    r, f = np.asarray(rates, dtype=float), np.asarray(accel, dtype=float)
    bias = r - w
    fn = np.abs(f).sum(axis=1)            # accepted, with a usable specific force
    ok = np.nonzero(_any_of(status, _USED) & np.isfinite(r.sum(axis=1)) & np.isfinite(fn) & (fn > 0.0))[0]
    starts = np.nonzero(_any_of(status[ok], _SEGMENT_START))[0]
    bounds = np.concatenate(([0], starts[starts > 0], [len(ok)]))
    use_mag = aiding.correction == 'gravity_mag' and mag_stamps is not None and len(mag_stamps) > 0
    ms = np.asarray(mag_stamps, dtype=np.int64) if use_mag else None
    mf = np.asarray(mag_fields, dtype=float) if use_mag else None
    for a, b in zip(bounds[:-1], bounds[1:]):
        seg = ok[a:b]
        if len(seg) < 3:
            continue
        sm, fm = _segment_mag(st[seg], ms, mf)
        q[seg], w[seg], sd[seg], bias[seg] = _segment(st[seg], r[seg], f[seg], sm, fm, q[seg[0]], bias[seg],
                                                      sd[seg], status[seg], config, aiding, opt)
    return q, status, w, sd, counts, bias


#: the forward pass's statuses whose samples the offline estimate is made of
_USED = ACCEPTED_STATUSES + ('awaiting_heading',)
#: statuses where the filter started again: the estimate is made in separate stretches
_SEGMENT_START = ('time_jump_reset', 'gap_restart')


def _any_of(status, names):
    # (N,) bool: the status is one of ``names`` (a few comparisons: faster than np.isin on strings)
    out = np.zeros(len(status), dtype=bool)
    for name in names:
        out |= status == name
    return out


def _segment_mag(st, ms, mf):
    # the fields stamped within the stretch, in stamp order (one before it: nothing to level it with)
    if ms is None:
        return None, None
    k = (ms >= st[0]) & (ms <= st[-1]) & np.all(np.isfinite(mf), axis=1)
    if not k.any():
        return None, None
    order = np.argsort(ms[k], kind='stable')
    return ms[k][order], mf[k][order]


def _segment(st, r, f, ms, mf, q0, b_f, sd_f, s_f, config, aiding, opt):
    # one stretch of accepted samples in time order, with the forward pass's start attitude,
    # bias, stddev and statuses over it: (q, w, stddev, bias)
    t = (st - st[0]) * 1e-9
    dt = float(np.median(np.diff(t)))

    def sigma(seconds):               # a time scale in samples
        return seconds / dt if dt > 0.0 else 0.0
    # the backward pass: time mirrored (stamps still increasing), so the rates change sign
    cfg_b = replace(config, bias_estimation_duration=0.0)
    mirror = st[0] + st[-1]
    kw = {} if ms is None else {'mag_stamps': mirror - ms[::-1], 'mag_fields': mf[::-1]}
    _, s_b, w_b, sd_b, _ = filter_run(mirror - st[::-1], -r[::-1], cfg_b, aiding, accel=f[::-1], **kw)
    b_b = (r[::-1] + w_b)[::-1]                         # its bias is -b: -(-r - w)
    ok_f, ok_b = _any_of(s_f, ACCEPTED_STATUSES), _any_of(s_b, ACCEPTED_STATUSES)[::-1]
    # each pass's weight: the information it has gathered since it began, which saturates at
    # the bias forgetting time (an estimator that forgets holds about that much of the past)
    T = max(aiding.bias_forgetting_time, 1e-3)
    i_f = np.where(ok_f, -np.expm1(-t / T), 0.0) + 1e-12
    i_b = np.where(ok_b, -np.expm1(-(t[-1] - t) / T), 0.0) + 1e-12
    bias = (i_f[:, None] * np.where(ok_f[:, None], b_f, 0.0) + i_b[:, None] * np.where(ok_b[:, None], b_b, 0.0))
    bias = _smooth(bias / (i_f + i_b)[:, None], sigma(opt.bias_smoothing))
    # the two passes' errors are nearly independent: their information adds
    sd = 1.0 / np.sqrt(1.0 / np.maximum(sd_f, 1e-12) ** 2 + 1.0 / np.maximum(sd_b[::-1], 1e-12) ** 2)
    cfg = replace(config, gyro_bias=(0.0, 0.0, 0.0), bias_estimation_duration=0.0)
    q_g, _, w = propagate(st, r - bias, cfg, initial_q=tuple(q0), with_rates=True)
    q = multiply_arrays(_incl_correction(q_g, f, sigma(opt.incl_smoothing)), q_g)
    if ms is not None:
        q = multiply_arrays(_heading_correction(st, q, ms, mf, aiding, sigma(opt.heading_smoothing)), q)
    return q, w, sd, bias


def _smooth(x, sigma):
    # zero-phase near-Gaussian kernel of 1-sigma ``sigma`` samples: three running means (O(N)
    # whatever the width), the end samples held beyond the ends (no lag, no start transient)
    half = int(round(0.5 * (math.sqrt(4.0 * sigma * sigma + 1.0) - 1.0)))
    if half <= 0:
        return x
    for _ in range(3):
        x = _box(x, half)
    return x


def _box(x, half):
    # the mean over samples k-half..k+half
    n = len(x)
    pad = np.concatenate((np.repeat(x[:1], half + 1, axis=0), x, np.repeat(x[-1:], half, axis=0)))
    c = np.cumsum(pad, axis=0)
    return (c[2 * half + 1:] - c[:n]) / (2 * half + 1)


def _incl_correction(q_g, f, sigma):
    # (N, 4) rotations from the left that turn the smoothed strapdown specific-force direction
    # up (-z): there the accelerations of a body that comes back average out
    u = _smooth(rotate_vector(np.ascontiguousarray(q_g), np.ascontiguousarray(f)), sigma)
    u /= np.linalg.norm(u, axis=1)[:, None]
    cw = np.sqrt(np.maximum(0.5 * (1.0 - u[:, 2]), 1e-18))
    return np.stack((cw, -0.5 * u[:, 1] / cw, 0.5 * u[:, 0] / cw, np.zeros(len(u))), axis=1)


def _heading_correction(st, q6, ms, mf, aiding, sigma):
    # (N, 4) rotations about down that turn the smoothed horizontal field to the declination;
    # a field is levelled with the 6D attitude of the first IMU stamp at or after its own
    k = np.minimum(np.searchsorted(st, ms, side='left'), len(st) - 1)
    m = rotate_vector(np.ascontiguousarray(q6[k]), np.ascontiguousarray(mf))
    n = np.linalg.norm(m, axis=1)
    h = np.hypot(m[:, 0], m[:, 1])
    use = (n > 0.0) & (h > 0.0)
    dip = np.arctan2(m[:, 2], np.maximum(h, 1e-300))
    if aiding.mag_rejection and use.any():
        # disturbed: norm or dip off the recording's own median (the whole bag is the reference)
        n0, d0 = np.median(n[use]), np.median(dip[use])
        use &= (np.abs(n / n0 - 1.0) < aiding.mag_norm_threshold)
        use &= (np.abs(dip - d0) < math.radians(aiding.mag_dip_threshold_deg))
    if not use.any():
        return np.tile([1.0, 0.0, 0.0, 0.0], (len(st), 1))
    acc = np.zeros((len(st), 3))          # sums of unit horizontal directions at the IMU samples, and counts
    for j, v in enumerate((m[use, 0] / h[use], m[use, 1] / h[use], np.ones(int(use.sum())))):
        acc[:, j] = np.bincount(k[use], weights=v, minlength=len(st))
    acc = _smooth(acc, sigma)
    have = np.nonzero(acc[:, 2] > 1e-9)[0]
    i = np.arange(len(st))
    yaw = np.arctan2(np.interp(i, have, acc[have, 1] / acc[have, 2]), np.interp(i, have, acc[have, 0] / acc[have, 2]))
    delta = math.radians(aiding.magnetic_declination_deg) - yaw
    z = np.zeros(len(st))
    return np.stack((np.cos(0.5 * delta), z, z, np.sin(0.5 * delta)), axis=1)
