# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Gyro-to-truth timing: how far a gyro stream lags the recording's ground truth.

The truth's mean body rate over each interval between consecutive truth samples (from the
relative rotation of the two orientations) is compared with the gyro, linearly interpolated at
the interval's midpoint plus a trial lag; a constant bias is fitted for every trial lag, and
the lag with the smallest RMS difference wins (refined by a parabola through its neighbours).
The result is the ``gyro_time_offset`` to configure: the shift that puts each sample at the
time it describes (negative when the gyro is late).
"""
import math

import numpy as np

from ..errors import InvalidInputError
from ..geometry.quaternion import multiply_arrays, rotation_vector_from_quaternion

__all__ = ['estimate_time_offset']


def estimate_time_offset(stamps_ns, rates, truth_stamps_ns, truth_q, rate_model='instantaneous',
                         max_lag_samples=3.0, min_rate=0.05):
    """``(gyro_time_offset_s, details)`` for a recording with ground truth.

    Args:
        stamps_ns: (N,) gyro stamps (int ns), increasing.
        rates: (N, 3) gyro rates (rad/s) in the axes of the truth's body frame (bias allowed).
        truth_stamps_ns: (M,) truth stamps (int ns), increasing (gaps allowed).
        truth_q: (M, 4) truth orientations (w, x, y, z) of that body frame in any fixed world.
        rate_model: ``'instantaneous'`` (a sample is the rate at its stamp) or ``'average'`` (the
            mean since the previous sample, centred half a period earlier).
        max_lag_samples: lags searched, in gyro sample periods either side of zero.
        min_rate: rad/s; truth intervals turning slower than this are left out (rest adds no
            timing information, only noise).

    Returns:
        The offset in seconds, and a dict with ``lag_samples`` (gyro late by this many periods
        under the instantaneous reading), ``period_s``, ``rms_rad_s`` at the best lag and at
        zero, and ``intervals`` used. Raises InvalidInputError when too little motion overlaps.
    """
    t = np.asarray(stamps_ns, dtype=np.int64)
    w = np.asarray(rates, dtype=float)
    tt = np.asarray(truth_stamps_ns, dtype=np.int64)
    qt = np.asarray(truth_q, dtype=float)
    if len(t) < 10 or w.shape != (len(t), 3) or qt.shape != (len(tt), 4):
        raise InvalidInputError('estimate_time_offset: need at least 10 gyro samples (N, 3) and '
                                'truth orientations (M, 4)')
    if rate_model not in ('instantaneous', 'average'):
        raise InvalidInputError(f'estimate_time_offset: rate_model {rate_model!r} is not '
                                "'instantaneous' or 'average'")
    period = float(np.median(np.diff(t)))
    d = np.diff(tt)
    pair = (d > 0) & (d <= 1.5 * period)           # consecutive truth samples, no gap
    conj = qt[:-1][pair] * np.array([1.0, -1.0, -1.0, -1.0])
    dq = multiply_arrays(conj, qt[1:][pair])
    w_truth = np.asarray(rotation_vector_from_quaternion(dq)) / (d[pair, None] * 1e-9)
    mid = (tt[:-1][pair] + tt[1:][pair]) * 0.5
    use = (np.linalg.norm(w_truth, axis=1) > min_rate) & (mid > t[0] + max_lag_samples * period) \
        & (mid < t[-1] - max_lag_samples * period)
    if use.sum() < 50:
        raise InvalidInputError(f'estimate_time_offset: only {int(use.sum())} moving truth '
                                'intervals overlap the gyro stream (need 50)')
    w_truth, mid = w_truth[use], mid[use] - t[0]
    tg = (t - t[0]).astype(float)
    taus = np.linspace(-max_lag_samples, max_lag_samples, int(round(40 * max_lag_samples)) + 1)

    def rms(tau):
        g = np.stack([np.interp(mid + tau * period, tg, w[:, j]) for j in range(3)], 1)
        r = g - w_truth
        r -= r.mean(axis=0)                        # the best constant bias for this lag
        return float(np.sqrt(np.mean(np.sum(r * r, axis=1))))
    vals = np.array([rms(x) for x in taus])
    k = int(np.argmin(vals))
    lag = float(taus[k])
    if 0 < k < len(taus) - 1:                      # parabola through the three best
        a, b, c = vals[k - 1], vals[k], vals[k + 1]
        den = a - 2.0 * b + c
        if den > 0.0:
            lag += 0.5 * (a - c) / den * (taus[1] - taus[0])
    centre = 0.5 if rate_model == 'average' else 0.0
    offset = -(lag - centre) * period * 1e-9
    details = {'lag_samples': lag, 'period_s': period * 1e-9, 'rms_rad_s': rms(lag),
               'rms_at_zero_rad_s': rms(0.0), 'intervals': int(len(mid)),
               'at_search_edge': k in (0, len(taus) - 1)}
    if not math.isfinite(offset):
        raise InvalidInputError('estimate_time_offset: no finite estimate')
    return offset, details
