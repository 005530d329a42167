# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Offline batch propagation: whole arrays of samples through ``AttitudeIntegrator.run``.

The loop runs in C where the kernels are built (the per-sample hot path; every other sample
goes through the same Python classification), so a bag replay gives bit for bit the
attitudes the node computes sample by sample.
"""
import numpy as np

from .integrator import AttitudeIntegrator, STATUSES

__all__ = ['propagate']

_STATUS_NAMES = np.array(STATUSES, dtype=object)


def propagate(stamps_ns, rates, config, accel=None, rates_valid=None, initial_q=None, with_rates=False):
    """Attitude after every sample.

    Args:
        stamps_ns: (N,) int64 sample stamps (ns).
        rates: (N, 3) body rates (rad/s, frd).
        config: ``IntegratorConfig``.
        accel: optional (N, 3) specific force (m/s^2, frd).
        rates_valid: optional (N,) bool (False where angular_velocity_covariance[0] == -1).
        initial_q: optional (w, x, y, z) start attitude instead of the configured one.
        with_rates: also return the bias-corrected body rate after each sample.

    Returns:
        (q, status) or (q, status, w): (N, 4) ``q_frd_ned`` at each sample's stamp (unchanged
        by a rejected one), an (N,) array of status strings as ``AttitudeIntegrator.update``
        returns them, and (N, 3) ``w_frd_ned`` rad/s.
    """
    it = AttitudeIntegrator(config)
    if initial_q is not None:
        it.reset(tuple(initial_q))
    q, w, codes = it.run(stamps_ns, rates, accel, rates_valid)
    if with_rates:
        return q, _STATUS_NAMES[codes], w
    return q, _STATUS_NAMES[codes]
