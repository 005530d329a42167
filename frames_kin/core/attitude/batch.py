# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Offline batch propagation: whole arrays of samples through ``AttitudeIntegrator.run``.

The loop runs in C where the kernels are built (the per-sample hot path; every other sample
goes through the same Python classification), so a bag replay gives bit for bit the
attitudes the node computes sample by sample.
"""
import numpy as np

from .integrator import ACCEPTED_STATUSES, AttitudeIntegrator, STATUS_CODE, STATUSES
from .._native import kernels
from ..errors import InvalidInputError

__all__ = ['filter_run', 'propagate']

_STATUS_NAMES = np.array(STATUSES, dtype=object)


def propagate(stamps_ns, rates, config, accel=None, rates_valid=None, initial_q=None, with_rates=False,
              counts=None):
    """Attitude after every sample.

    Args:
        stamps_ns: (N,) int64 sample stamps (ns).
        rates: (N, 3) body rates (rad/s, frd).
        config: ``IntegratorConfig``.
        accel: optional (N, 3) specific force (m/s^2, frd).
        rates_valid: optional (N,) bool (False where angular_velocity_covariance[0] == -1).
        initial_q: optional (w, x, y, z) start attitude instead of the configured one.
        with_rates: also return the bias-corrected body rate after each sample.
        counts: optional dict, updated with the integrator's counts (the node's ``count_*``).

    Returns:
        (q, status) or (q, status, w): (N, 4) ``q_frd_ned`` at each sample's stamp (unchanged
        by a rejected one), an (N,) array of status strings as ``AttitudeIntegrator.update``
        returns them, and (N, 3) ``w_frd_ned`` rad/s.
    """
    it = AttitudeIntegrator(config)
    if initial_q is not None:
        it.reset(tuple(initial_q))
    q, w, codes = it.run(stamps_ns, rates, accel, rates_valid)
    if counts is not None:
        counts.update(it.counts)
    if with_rates:
        return q, _STATUS_NAMES[codes], w
    return q, _STATUS_NAMES[codes]


def filter_run(stamps_ns, rates, config, aiding, accel=None, rates_valid=None, mag_stamps=None,
               mag_fields=None, explicit_initial=False, initial_q=None, pure_python=False, mag_before=None,
               per_sample=False):
    """``AttitudeFilter`` over a recording, the node's per-sample path (the batch twin of
    ``aiding.AttitudeFilter.update``/``add_mag``).

    Magnetometer samples (``mag_stamps`` (M,) int64 ns, ``mag_fields`` (M, 3) in frd, any unit)
    are queued before IMU sample ``mag_before[j]`` ((M,) non-decreasing indices: where each
    arrived, as a node receives them; ``arrival.mag_before`` gives it from record times). By
    default: before the first IMU sample whose stamp is later than theirs (never late).

    With the kernels built and the excursion gate off (the default), the loop runs in C
    (``_filter.c``, the same numbers bit for bit); ``pure_python=True`` forces the Python loop
    over the Python step; ``per_sample=True`` runs the Python loop over ``AttitudeFilter.update``
    as the node calls it (the compiled step where built, unless ``pure_python``).

    Returns ``(q, status, w, stddev, counts)``: (N, 4) ``q_frd_ned``, (N,) status strings,
    (N, 3) bias-corrected ``w_frd_ned`` rad/s, (N, 2) inclination and heading 1-sigma (rad),
    and the filter's counts.
    """
    from .aiding import AttitudeFilter, FILTER_COUNTS
    st, r, a, ok, ms, mf = _filter_inputs(stamps_ns, rates, accel, rates_valid, mag_stamps, mag_fields)
    mb = _mag_before(st, ms, mag_before)
    # the compiled loop reads only f.it and the parameters; the Python loop steps f as the node does
    f = AttitudeFilter(config, aiding, explicit_initial or initial_q is not None,
                       pure_python=pure_python or not per_sample)
    if initial_q is not None:
        f.reset(tuple(initial_q))
    n = len(st)
    if f.compiled_batch and not (pure_python or per_sample):
        q, w, sd = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 2))
        codes = np.empty(n, dtype=np.int8)
        counts = kernels.filter_batch(
            f.it, f._kernel_params(),
            (f._known, f.explicit_initial, len(ACCEPTED_STATUSES), STATUS_CODE['time_jump_reset'],
             STATUS_CODE['awaiting_heading']),
            st, r, a, None if ok is None else ok.view(np.uint8), ms, mf, mb, q, w, sd, codes, STATUS_CODE)
        for k, v in zip(FILTER_COUNTS, counts):
            f.counts[k] += v
        return q, _STATUS_NAMES[codes].astype(str), w, sd, dict(f.counts)
    q, w, sd = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 2))
    status = np.empty(n, dtype=object)
    ok = [True] * n if ok is None else ok.tolist()
    st, r, ms, mf, mb = st.tolist(), r.tolist(), ms.tolist(), mf.tolist(), mb.tolist()
    a = None if a is None else a.tolist()
    j = 0
    for k in range(n):
        while j < len(ms) and mb[j] <= k:
            f.add_mag(ms[j], mf[j])
            j += 1
        status[k] = f.update(st[k], r[k], None if a is None else a[k], ok[k])
        q[k] = f.q_at_stamp
        w[k] = f.angular_velocity
        sd[k] = (f.inclination_stddev, f.heading_stddev)
    return q, status.astype(str), w, sd, dict(f.counts)


def _mag_before(st, ms, mag_before):
    # (M,) int64: the IMU index each field is queued before (both loops read only this)
    if mag_before is not None:
        mb = np.ascontiguousarray(mag_before, dtype=np.int64)
        if mb.shape != ms.shape or (len(mb) and (np.diff(mb) < 0).any()):
            raise InvalidInputError(f'filter_run: mag_before must be ({len(ms)},) non-decreasing indices')
        return mb
    if not len(st) or (np.diff(st) >= 0).all():
        return np.maximum.accumulate(np.searchsorted(st, ms, side='right')).astype(np.int64)
    mb, k, n = np.empty(len(ms), dtype=np.int64), 0, len(st)     # stamps that go back: in order
    stl = st.tolist()
    for j, s in enumerate(ms.tolist()):
        while k < n and not s < stl[k]:
            k += 1
        mb[j] = k
    return mb


def _filter_inputs(stamps_ns, rates, accel, rates_valid, mag_stamps, mag_fields):
    # one set of checks and conversions for both loops, so they see the same numbers
    def ints(x, name):
        x = np.ascontiguousarray(x)
        if x.size and x.dtype.kind not in 'iu':
            raise InvalidInputError(f'filter_run: {name} must be integer nanoseconds, got {x.dtype}')
        return x.astype(np.int64)

    def rows(x, name, m):
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (m, 3):
            raise InvalidInputError(f'filter_run: {name} must have shape ({m}, 3), got {x.shape}')
        return x
    st = ints(stamps_ns, 'stamps_ns')
    if st.ndim != 1:
        raise InvalidInputError(f'filter_run: stamps_ns must have shape (N,), got {st.shape}')
    n = len(st)
    r = rows(rates, 'rates', n)
    a = None if accel is None else rows(accel, 'accel', n)
    ok = None if rates_valid is None else np.ascontiguousarray(rates_valid, dtype=bool)
    if ok is not None and ok.shape != (n,):
        raise InvalidInputError(f'filter_run: rates_valid must have shape ({n},), got {ok.shape}')
    if (mag_stamps is None) != (mag_fields is None):
        raise InvalidInputError('filter_run: give mag_stamps and mag_fields together')
    ms = ints([] if mag_stamps is None else mag_stamps, 'mag_stamps')
    if ms.ndim != 1:
        raise InvalidInputError(f'filter_run: mag_stamps must have shape (M,), got {ms.shape}')
    mf = rows(np.empty((0, 3)) if mag_fields is None else mag_fields, 'mag_fields', len(ms))
    return st, r, a, ok, ms, mf
