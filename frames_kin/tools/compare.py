# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Attitude comparison (errors by stamp) and the plot of ``--plot``."""
import math

import numpy as np

from ..core.geometry.checks import check_quaternion
from ..core.geometry.euler import euler_from_quaternion


def match(stamps_a, stamps_b):
    """Indices (ia, ib) of the stamps present in both (exact ns match)."""
    common, ia, ib = np.intersect1d(stamps_a, stamps_b, assume_unique=False, return_indices=True)
    return ia, ib


def errors_deg(q_est, q_ref):
    """Sign-invariant attitude error per row, degrees: ``4 atan2(|a - b|, |a + b|)`` of the
    normalised rows, ``b`` signed so that ``a . b >= 0`` (half the rotation angle lies between
    them in 4-space). Identical rows give exactly 0, where ``angle_between``'s product ``a* b``
    leaves its rounding (1e-17 rad); other rows agree with it to rounding."""
    a = check_quaternion(q_est, 'errors_deg', 'q_est')
    b = check_quaternion(q_ref, 'errors_deg', 'q_ref')
    b = np.where(np.einsum('...i,...i->...', a, b)[..., None] < 0.0, -b, b)
    return np.degrees(4.0 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1)))


def heading_inclination_deg(q_est, q_ref):
    """(heading, inclination) error per row, degrees, of ``e = q_est (x) q_ref^-1`` (both map
    the body into a world whose z axis is vertical, up or down): BROAD's split, heading
    ``2 atan|e_z / e_w|`` and inclination ``2 acos sqrt(e_w^2 + e_z^2)``."""
    from ..core.geometry.quaternion import multiply_arrays, conjugate
    e = multiply_arrays(np.asarray(q_est, dtype=float), conjugate(np.asarray(q_ref, dtype=float)))
    w, z = np.abs(e[:, 0]), e[:, 3]
    head = 2.0 * np.arctan2(np.abs(z), w)
    incl = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return np.degrees(head), np.degrees(incl)


def summary(t_s, err_deg, at_s=()):
    """max, RMS and the error at given times: s from the first compared sample, taken at the
    compared sample nearest to that time (none past the last one)."""
    out = {'samples': int(len(err_deg)), 'max_deg': float(np.max(err_deg)),
           'rms_deg': float(math.sqrt(np.mean(err_deg ** 2))), 'at': {}}
    for a in at_s:
        target = t_s[0] + a
        if target > t_s[-1]:
            continue
        k = int(np.searchsorted(t_s, target))
        if k > 0 and (k == len(t_s) or target - t_s[k - 1] <= t_s[k] - target):
            k -= 1
        out['at'][a] = (float(t_s[k] - t_s[0]), float(err_deg[k]))
    return out


def broken_at_wraps(t, a_deg):
    """(t, a) with a NaN between samples where an angle wraps by more than 180 deg, so a line
    plot does not draw a vertical stroke across the panel at each +-180 deg wrap."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(a_deg, dtype=float)
    jumps = np.nonzero(np.abs(np.diff(a)) > 180.0)[0] + 1
    return np.insert(t, jumps, np.nan), np.insert(a, jumps, np.nan)


def figure(t_s, q_est, q_ref, err_deg, ref_label, others=()):
    """The matplotlib figure of ``plot``: Euler 3-2-1 angles of estimate and reference, and the
    error against time, with the errors of ``others`` ((label, t_s, err_deg) of estimators run
    beside it) in the same panel (the caller closes it)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    e = np.degrees(euler_from_quaternion(q_est, 'XYZ', extrinsic=True))
    r = np.degrees(euler_from_quaternion(q_ref, 'XYZ', extrinsic=True))
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    for i, name in enumerate(('roll', 'pitch', 'yaw')):
        axes[i].plot(*broken_at_wraps(t_s, r[:, i]), color='0.3', lw=2.2, label=ref_label)
        axes[i].plot(*broken_at_wraps(t_s, e[:, i]), color='tab:blue', lw=1.0, label='frames_kin')
        axes[i].set_ylabel(f'{name} [deg]')
        axes[i].grid(alpha=0.3)
    axes[0].legend(loc='upper right')
    axes[3].plot(t_s, err_deg, color='tab:red', label='frames_kin')
    for (name, t_o, e_o), color in zip(others, ('tab:gray', 'tab:green', 'tab:purple', 'tab:orange')):
        axes[3].plot(t_o, e_o, color=color, lw=1.0, label=name)
    if others:
        axes[3].legend(loc='upper left')
    axes[3].set_ylabel('error [deg]')
    axes[3].set_xlabel('time [s]')
    axes[3].grid(alpha=0.3)
    axes[0].set_title(f'attitude against {ref_label}: max {err_deg.max():.3g} deg, '
                      f'RMS {math.sqrt(np.mean(err_deg ** 2)):.3g} deg')
    fig.tight_layout()
    return fig


def plot(path, t_s, q_est, q_ref, err_deg, ref_label, others=()):
    """Write ``figure`` to ``path`` (PNG)."""
    import matplotlib.pyplot as plt
    fig = figure(t_s, q_est, q_ref, err_deg, ref_label, others)
    try:
        fig.savefig(path, dpi=100, format='png')
    finally:
        plt.close(fig)
