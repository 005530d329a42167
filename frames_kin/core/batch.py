# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Offline batch propagation: whole arrays of samples at numpy speed, same result as
``AttitudeIntegrator`` fed one sample at a time.

The steps compose associatively, so after the per-step increments are computed in bulk the
attitudes are a prefix product (a blocked scan: ~sqrt(N) vectorised passes). A stream with
anything the fast path does not cover (a rejected sample, a gap, a reset, Earth rate,
accelerometer levelling, the teaching methods) runs through the sequential integrator, so
the rules are always the same ones.
"""
import math

import numpy as np

from .integrator import _poly_increment, _q_times_exp, AttitudeIntegrator
from .quaternion import _mul_np, _mul_tuple, quaternion_from_rotation_vector

__all__ = ['propagate']


def propagate(stamps_ns, rates, config, accel=None, rates_valid=None):
    """Attitude after every sample.

    Args:
        stamps_ns: (N,) int64 sample stamps (ns).
        rates: (N, 3) body rates (rad/s, frd).
        config: ``IntegratorConfig``.
        accel: optional (N, 3) specific force (m/s^2, frd).
        rates_valid: optional (N,) bool (False where angular_velocity_covariance[0] == -1).

    Returns:
        (q, status): (N, 4) ``q_frd_ned`` after each sample (unchanged by a rejected one) and
        an (N,) array of status strings as ``AttitudeIntegrator.update`` returns them.
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    w = np.asarray(rates, dtype=float)
    n = len(stamps)
    if w.shape != (n, 3):
        raise ValueError(f'propagate: rates must have shape ({n}, 3), got {w.shape}')
    fast = _fast_start(stamps, w, config, accel, rates_valid)
    if fast is None:
        return _sequential(stamps, w, config, accel, rates_valid)
    return fast


def _sequential(stamps, w, config, accel, rates_valid):
    it = AttitudeIntegrator(config)
    q = np.empty((len(stamps), 4))
    status = np.empty(len(stamps), dtype=object)
    wl = w.tolist()
    al = accel.tolist() if accel is not None else None
    for k, t in enumerate(stamps.tolist()):
        status[k] = it.update(t, wl[k], al[k] if al is not None else None,
                              True if rates_valid is None else bool(rates_valid[k]))
        q[k] = it.q
    return q, status


def _fast_start(stamps, w, c, accel, rates_valid):
    n = len(stamps)
    if (c.integrator not in ('exp', 'magnus4') or c.earth_rate or n < 5
            or c.initial_attitude_source == 'accelerometer'):
        return None
    if rates_valid is not None and not np.all(rates_valid):
        return None
    if not np.all(np.isfinite(w)) or np.any(np.abs(w) > c.max_rate) or stamps[0] <= 0:
        return None
    d = np.diff(stamps)
    if np.any(d <= 0) or (c.constant_dt == 0.0 and np.any(d > c.max_dt * 1e9)):
        return None
    status = np.full(n, 'accepted', dtype=object)
    bias = np.asarray(c.gyro_bias)
    start = 0
    q0 = c.initial_q()
    if c.bias_estimation_duration > 0.0:
        inside = (stamps - stamps[0]) < c.bias_estimation_duration * 1e9
        start = int(np.argmin(inside)) if not np.all(inside) else n
        if start >= n:
            return None
        rest = w[:start + 1]
        if rest.std(axis=0).max() > c.stationarity_max_std:
            return None                      # the sequential path reports or retries
        # same summation as the sequential path (running sums of floats)
        bias = np.array([sum(rest[:, i].tolist()) / len(rest) for i in range(3)])
        status[:start] = 'initializing'
    wn = w[start:] - bias
    if c.constant_dt > 0.0:
        t = stamps[start] * 1e-9 + c.constant_dt * np.arange(n - start)
    else:
        t = stamps[start:] * 1e-9
    q = np.empty((n, 4))
    q[:start + 1] = q0
    if c.integrator == 'exp':
        dt = np.diff(t)
        steps = quaternion_from_rotation_vector(wn[:-1] * dt[:, None])
        q[start + 1:] = _prefix(q0, steps)
    else:
        q[start + 1:] = _magnus_batch(q0, t, wn)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q, status


def _magnus_batch(q0, t, w):
    m = len(t)
    nodes = [(float(t[k]), *map(float, w[k])) for k in range(min(4, m))]
    out = np.empty((m - 1, 4))
    # start-up exactly as the sequential path: re-integrated from the first node
    for j in range(1, min(4, m)):
        qq = q0
        for i in range(j):
            phi = _poly_increment(nodes[:j + 1], i)
            qq = _q_times_exp(qq, *phi)
        out[j - 1] = qq
    if m <= 4:
        return out
    phi = _cubic_phi(t[4:], t[3:-1], t[2:-2], t[1:-3], w[4:], w[3:-1], w[2:-2], w[1:-3])
    steps = quaternion_from_rotation_vector(phi)
    out[3:] = _prefix(tuple(out[2]), steps)
    return out


def _cubic_phi(t2, t1, t0, tm, wb, wa, wc, wd):
    """Vectorised ``integrator._magnus_cubic`` (arguments: end, start, older, oldest node)."""
    h = (t2 - t1)[:, None]
    u1 = (t0 - t1)[:, None]
    u0 = (tm - t1)[:, None]
    d1 = (wb - wa) / h
    e12 = (wc - wb) / (u1 - h)
    f2 = (e12 - d1) / u1
    g2 = ((wd - wc) / (u0 - u1) - e12) / (u0 - h)
    f3 = (g2 - f2) / u0
    C0 = wa * h
    C1 = (d1 - h * f2 + h * u1 * f3) * h * h
    C2 = (f2 - (h + u1) * f3) * h ** 3
    C3 = f3 * h ** 4
    eye = C0 + C1 / 2.0 + C2 / 3.0 + C3 / 4.0
    A = (C1 + C2) / 12.0 + 0.075 * C3
    B = C2 / 60.0 + C3 / 48.0
    return eye + np.cross(C0, A) + np.cross(C1, B) + np.cross(C2, C3) / 168.0


def _prefix(q0, steps):
    """``q0 (x) s_1 (x) ... (x) s_k`` for every k: a blocked scan over (M, 4) steps."""
    m = len(steps)
    b = max(1, int(math.sqrt(m)))
    nb = -(-m // b)
    pad = np.zeros((nb * b, 4))
    pad[:, 0] = 1.0
    pad[:m] = steps
    blk = pad.reshape(nb, b, 4)
    acc = blk[:, 0].copy()
    inner = np.empty_like(blk)
    inner[:, 0] = acc
    for j in range(1, b):
        acc = _mul_np(acc, blk[:, j])
        inner[:, j] = acc
    carry = np.empty((nb, 4))
    cq = tuple(q0)
    for i in range(nb):
        carry[i] = cq
        cq = _mul_tuple(cq, tuple(inner[i, -1]))
    return _mul_np(carry[:, None, :], inner).reshape(nb * b, 4)[:m]
