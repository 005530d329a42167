# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Validators at the core's boundary (pytransform3d's ``check_*`` idea).

Each returns a clean float64 numpy array or raises a specific ``InvalidInputError``
whose message says which function and argument were wrong, and where (row index).
"""
import math

import numpy as np

from ..errors import NonFiniteError, NotRotationMatrixError, NotUnitQuaternionError, ShapeError

#: tf2 rejects quaternions whose norm is further than this from 1.
QUATERNION_NORM_TOLERANCE = 1e-3
#: max |R^T R - I| and |det R - 1| accepted as a rotation matrix.
ROTATION_TOLERANCE = 1e-6


def _finite(a, where, name):
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise NonFiniteError(f'{where}: {name} holds a non-finite value at index {tuple(bad)}')


def check_array(a, tail, where, name='input'):
    """Return ``a`` as a float64 array of shape ``tail`` or ``(N,) + tail``; finite."""
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f'{where}: {name} is not numeric: {exc}') from None
    if arr.shape[-len(tail):] != tail or arr.ndim not in (len(tail), len(tail) + 1):
        raise ShapeError(f'{where}: {name} must have shape {tail} or (N, {", ".join(map(str, tail))}),'
                         f' got {arr.shape}')
    _finite(arr, where, name)
    return arr


def check_vector(v, where, name='vector'):
    """Finite 3-vector(s): shape (3,) or (N, 3)."""
    return check_array(v, (3,), where, name)


def check_quaternion(q, where, name='q', tolerance=QUATERNION_NORM_TOLERANCE, normalize=True):
    """Finite quaternion(s) (w, x, y, z) within ``tolerance`` of unit norm; returned normalised.

    ``normalize=False`` returns ``(q, |q|^2)`` unchanged, for callers that fold the norm in.
    """
    arr = check_array(q, (4,), where, name)
    n2 = np.einsum('...i,...i->...', arr, arr)
    n = np.sqrt(n2)
    bad = np.abs(n - 1.0) > tolerance
    if np.any(bad):
        i = int(np.argmax(bad)) if arr.ndim == 2 else None
        val = float(n[i]) if i is not None else float(n)
        at = f' at row {i}' if i is not None else ''
        raise NotUnitQuaternionError(f'{where}: {name} has norm {val:.6g}{at}; a unit quaternion '
                                     f'(norm within {tolerance:g} of 1) is required')
    if not normalize:
        return arr, n2
    return arr / n[..., None]


def check_matrix(R, where, name='R', tolerance=ROTATION_TOLERANCE):
    """Finite proper rotation matrix(es): shape (3, 3) or (N, 3, 3), orthonormal, det +1."""
    arr = check_array(R, (3, 3), where, name)
    eye_err, det = orthonormality(arr)
    bad = (eye_err > tolerance) | (np.abs(det - 1.0) > tolerance)
    if np.any(bad):
        i = int(np.argmax(bad)) if arr.ndim == 3 else None
        e = float(eye_err[i] if i is not None else eye_err)
        d = float(det[i] if i is not None else det)
        at = f' at index {i}' if i is not None else ''
        raise NotRotationMatrixError(f'{where}: {name}{at} is not a rotation matrix '
                                     f'(max|R^T R - I| = {e:.3g}, det = {d:.6g}, '
                                     f'tolerance {tolerance:g})')
    return arr


def orthonormality(R):
    """``max|R^T R - I|`` and ``det R`` of (3, 3) or (N, 3, 3), computed on columns (one pass each)."""
    c = [[R[..., i, j] for i in range(3)] for j in range(3)]      # c[j][i]: column j, row i

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    err = np.abs(dot(c[0], c[0]) - 1.0)
    for a, b in ((1, 1), (2, 2)):
        err = np.maximum(err, np.abs(dot(c[a], c[b]) - 1.0))
    for a, b in ((0, 1), (0, 2), (1, 2)):
        err = np.maximum(err, np.abs(dot(c[a], c[b])))
    x, y, z = c
    det = (x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0])
           + x[2] * (y[0] * z[1] - y[1] * z[0]))
    return err, det


def scalar_vector(v, where, name='vector'):
    """Fast path: a length-3 sequence of finite floats as a tuple of floats."""
    try:
        x, y, z = v
        x = float(x)
        y = float(y)
        z = float(z)
    except (TypeError, ValueError):
        raise ShapeError(f'{where}: {name} must be 3 numbers, got {v!r}') from None
    if not abs(x) + abs(y) + abs(z) < math.inf:
        raise NonFiniteError(f'{where}: {name} holds a non-finite value: {v!r}')
    return x, y, z


def scalar_quaternion(q, where, name='q', tolerance=QUATERNION_NORM_TOLERANCE):
    """Fast path: (w, x, y, z) of finite floats, within tolerance of unit norm; normalised."""
    try:
        w, x, y, z = q
        n2 = w * w + x * x + y * y + z * z
    except (TypeError, ValueError):
        raise ShapeError(f'{where}: {name} must be 4 numbers (w, x, y, z), got {q!r}') from None
    if not abs(n2 - 1.0) <= 2.0 * tolerance:
        n = math.sqrt(n2) if n2 == n2 and n2 < math.inf else n2
        if not abs(n - 1.0) <= tolerance:
            if n != n or n == math.inf:
                raise NonFiniteError(f'{where}: {name} holds a non-finite value: {q!r}')
            raise NotUnitQuaternionError(f'{where}: {name} has norm {n:.6g}; a unit quaternion '
                                         f'(norm within {tolerance:g} of 1) is required')
    if n2 == 1.0:
        return float(w), float(x), float(y), float(z)
    s = 1.0 / math.sqrt(n2)
    return w * s, x * s, y * s, z * s
