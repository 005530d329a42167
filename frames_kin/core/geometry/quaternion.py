# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Quaternions / Euler parameters: Hamilton product, scalar first ``(w, x, y, z)``.

An attitude ``q_b_a`` (orientation of frame b in frame a) rotates b-coordinates into
a-coordinates: ``u_a = q_b_a (x) u_b (x) q_b_a*``; its matrix is ``R_a_b``.
Composition: ``q_c_a = q_b_a (x) q_c_b``.

Every function takes a tuple (fast scalar path, returns tuples) or a numpy array of
shape (4,) / (N, 4) (batch path, returns arrays). Angles in radians.
"""
import math

import numpy as np

from .checks import (check_array, check_matrix, check_quaternion, check_vector,
                     QUATERNION_NORM_TOLERANCE, scalar_quaternion, scalar_vector)
from .._native import kernels
from ..errors import InvalidInputError

__all__ = [
    'angle_between', 'canonical', 'conjugate', 'identity', 'inverse', 'matrix_from_quaternion',
    'multiply', 'multiply_arrays', 'multiply_tuples', 'norm', 'normalize', 'quaternion_exp', 'quaternion_from_matrix',
    'quaternion_from_rotation_vector', 'quaternion_log', 'rotate_tuple',
    'rotate_vector', 'rotation_vector_from_quaternion', 'slerp',
]

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def identity():
    """The identity quaternion (1, 0, 0, 0)."""
    return IDENTITY


def _is_scalar(a):
    return type(a) is tuple or type(a) is list


def multiply_tuples(p, q):
    """Hamilton product ``p (x) q`` of two 4-sequences as a tuple, no checks (every scalar product)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def rotate_tuple(q, v):
    """``q (x) v (x) q*`` for a unit 4-sequence q and a 3-sequence v as a tuple, no checks."""
    # v' = v + 2w (u x v) + 2 u x (u x v) (u = vector part), 15 mul + 15 add.
    w, x, y, z = q
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty,
            vy + w * ty + z * tx - x * tz,
            vz + w * tz + x * ty - y * tx)


#: rotate_tuple for rotate_vector's checked tuples and lists: the kernel's twin where built
_rotate_checked = kernels.rotate_tuple if kernels is not None else rotate_tuple


def multiply(p, q):
    """Hamilton product ``p (x) q`` (no unit-norm requirement)."""
    if _is_scalar(p) and _is_scalar(q):
        return multiply_tuples(p, q)
    p = check_array(p, (4,), 'multiply', 'p')
    q = check_array(q, (4,), 'multiply', 'q')
    return multiply_arrays(p, q)


def multiply_arrays(p, q):
    """Hamilton product ``p (x) q`` of numpy arrays (..., 4), broadcast, no checks."""
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def _c_rows(a, width):
    # Arrays the compiled kernels take as they are: contiguous float64, shape (width,) or (N, width).
    return (type(a) is np.ndarray and a.dtype == np.float64 and 1 <= a.ndim <= 2
            and a.shape[-1] == width and a.flags.c_contiguous)


def conjugate(q):
    """``q*`` = (w, -x, -y, -z)."""
    if _is_scalar(q):
        w, x, y, z = q
        return (w, -x, -y, -z)
    q = check_array(q, (4,), 'conjugate', 'q')
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def norm(q):
    """``|q| = sqrt(q* q)``."""
    if _is_scalar(q):
        w, x, y, z = q
        return math.sqrt(w * w + x * x + y * y + z * z)
    q = check_array(q, (4,), 'norm', 'q')
    return np.sqrt(np.sum(q * q, axis=-1))


def inverse(q):
    """``q^-1 = q* / |q|^2``; raises for the zero quaternion."""
    if _is_scalar(q):
        w, x, y, z = q
        n2 = w * w + x * x + y * y + z * z
        if not n2 > 0.0:
            raise InvalidInputError(f'inverse: q = {q!r} has no inverse (zero norm)')
        return (w / n2, -x / n2, -y / n2, -z / n2)
    q = check_array(q, (4,), 'inverse', 'q')
    n2 = np.sum(q * q, axis=-1)
    if np.any(n2 == 0.0):
        raise InvalidInputError('inverse: a zero quaternion has no inverse')
    return conjugate(q) / n2[..., None]


def normalize(q):
    """``q / |q|``; raises for zero or non-finite q."""
    if _is_scalar(q):
        w, x, y, z = q
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if not 0.0 < n < math.inf:
            raise InvalidInputError(f'normalize: q = {q!r} cannot be normalised')
        return (w / n, x / n, y / n, z / n)
    q = check_array(q, (4,), 'normalize', 'q')
    n = np.sqrt(np.sum(q * q, axis=-1))
    if np.any(n == 0.0):
        raise InvalidInputError('normalize: a zero quaternion cannot be normalised')
    return q / n[..., None]


def canonical(q):
    """The representative of ``{q, -q}`` with w >= 0 (first non-zero component positive)."""
    if _is_scalar(q):
        for c in q:
            if c != 0.0:
                return tuple(q) if c > 0.0 else tuple(-v for v in q)
        return tuple(q)
    q = check_array(q, (4,), 'canonical', 'q')
    idx = np.argmax(q != 0.0, axis=-1)
    lead = np.take_along_axis(q.reshape(-1, 4), idx.reshape(-1, 1), axis=1).reshape(q.shape[:-1])
    return np.where((lead < 0.0)[..., None], -q, q)


def rotate_vector(q, v):
    """Active rotation ``q (x) v (x) q*``: for ``q_b_a`` maps ``v_b`` to ``v_a``.

    Uses v' = v + 2w (u x v) + 2 u x (u x v) (u = vector part): 15 mul + 15 add.
    """
    tq, tv = type(q), type(v)
    if (tq is tuple or tq is list) and (tv is tuple or tv is list):
        try:
            w, x, y, z = q
            vx, vy, vz = v
            n2 = w * w + x * x + y * y + z * z
        except (TypeError, ValueError):
            q = scalar_quaternion(q, 'rotate_vector')
            v = scalar_vector(v, 'rotate_vector', 'v')
            vx, vy, vz = v
            n2 = 1.0
        if not -1e-15 <= n2 - 1.0 <= 1e-15:          # unit to rounding: use as is
            q = scalar_quaternion(q, 'rotate_vector')
        if not abs(vx) + abs(vy) + abs(vz) < math.inf:
            scalar_vector(v, 'rotate_vector', 'v')
        # the checked values through rotate_tuple's formula, compiled where built (0.2 us, less
        # than the formula in Python: the 1.5x target of issue 3)
        return _rotate_checked(q, v)
    if kernels is not None and _c_rows(q, 4) and _c_rows(v, 3) and (q.ndim == 2 or v.ndim == 2):
        n = max(q.shape[0] if q.ndim == 2 else 1, v.shape[0] if v.ndim == 2 else 1)
        if q.size in (4, 4 * n) and v.size in (3, 3 * n):
            out = np.empty((n, 3))
            if kernels.rotate_vectors(q, v, out, QUATERNION_NORM_TOLERANCE) < 0:
                return out
            # a bad row: the checks below say which and why
    q, n2 = check_quaternion(q, 'rotate_vector', normalize=False)
    v = check_vector(v, 'rotate_vector', 'v')
    shape = np.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    w, x, y, z = np.moveaxis(q, -1, 0)
    vx, vy, vz = np.moveaxis(v, -1, 0)
    s = 2.0 / n2                      # t = 2 u x v / |q|^2: exact for any non-zero q
    tx = s * (y * vz - z * vy)
    ty = s * (z * vx - x * vz)
    tz = s * (x * vy - y * vx)
    out = np.empty((3,) + shape)
    out[0] = vx + w * tx + y * tz - z * ty
    out[1] = vy + w * ty + z * tx - x * tz
    out[2] = vz + w * tz + x * ty - y * tx
    return np.ascontiguousarray(np.moveaxis(out, 0, -1))


def matrix_from_quaternion(q):
    """Rotation matrix of a unit quaternion: ``q_b_a`` -> ``R_a_b`` (rows as tuples)."""
    if _is_scalar(q):
        w, x, y, z = scalar_quaternion(q, 'matrix_from_quaternion')
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz = x * y, x * z, y * z
        wx, wy, wz = w * x, w * y, w * z
        return ((1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)),
                (2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)),
                (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)))
    if kernels is not None and _c_rows(q, 4) and q.ndim == 2:
        out = np.empty((q.shape[0], 3, 3))
        if kernels.quat_to_matrix(q, out, QUATERNION_NORM_TOLERANCE) < 0:
            return out
        # a bad row: the checks below say which and why
    q, n2 = check_quaternion(q, 'matrix_from_quaternion', normalize=False)
    # arithmetic on columns, one interleaving copy at the end (numpy is slow on short
    # trailing axes); 2/|q|^2 folds the normalisation in
    w, x, y, z = np.moveaxis(q, -1, 0)
    s = 2.0 / n2
    x2, y2, z2 = s * x, s * y, s * z
    xx, yy, zz = x * x2, y * y2, z * z2
    xy, xz, yz = x * y2, x * z2, y * z2
    wx, wy, wz = w * x2, w * y2, w * z2
    out = np.empty((9,) + q.shape[:-1])
    out[0] = 1.0 - (yy + zz)
    out[1] = xy - wz
    out[2] = xz + wy
    out[3] = xy + wz
    out[4] = 1.0 - (xx + zz)
    out[5] = yz - wx
    out[6] = xz - wy
    out[7] = yz + wx
    out[8] = 1.0 - (xx + yy)
    return np.ascontiguousarray(np.moveaxis(out, 0, -1)).reshape(q.shape[:-1] + (3, 3))


def quaternion_from_matrix(R, *, check=True):
    """Unit quaternion (w >= 0) of ``R_a_b`` -> ``q_b_a``; robust for every rotation.

    Shepperd's method: start from the largest of (trace, r11, r22, r33), so 180-degree
    rotations (w = 0, where the seed's 1/(4 eps4) formula fails) are exact too.
    """
    if _is_scalar(R):
        try:
            (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = R
        except (TypeError, ValueError):
            raise InvalidInputError(f'quaternion_from_matrix: R must be 3x3, got {R!r}') from None
        if check:
            check_matrix(np.array(R, dtype=float), 'quaternion_from_matrix')
        tr = r11 + r22 + r33
        if tr >= r11 and tr >= r22 and tr >= r33:
            s = 2.0 * math.sqrt(1.0 + tr)
            q = (0.25 * s, (r32 - r23) / s, (r13 - r31) / s, (r21 - r12) / s)
        elif r11 >= r22 and r11 >= r33:
            s = 2.0 * math.sqrt(1.0 + r11 - r22 - r33)
            q = ((r32 - r23) / s, 0.25 * s, (r12 + r21) / s, (r13 + r31) / s)
        elif r22 >= r33:
            s = 2.0 * math.sqrt(1.0 + r22 - r11 - r33)
            q = ((r13 - r31) / s, (r12 + r21) / s, 0.25 * s, (r23 + r32) / s)
        else:
            s = 2.0 * math.sqrt(1.0 + r33 - r11 - r22)
            q = ((r21 - r12) / s, (r13 + r31) / s, (r23 + r32) / s, 0.25 * s)
        w, x, y, z = q
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if w < 0.0:
            n = -n
        return (w / n, x / n, y / n, z / n)
    R = check_matrix(R, 'quaternion_from_matrix') if check else np.asarray(R, dtype=float)
    single = R.ndim == 2
    Rb = R.reshape(-1, 3, 3)
    d = np.stack([Rb[:, 0, 0] + Rb[:, 1, 1] + Rb[:, 2, 2],
                  Rb[:, 0, 0], Rb[:, 1, 1], Rb[:, 2, 2]], axis=1)
    k = np.argmax(d, axis=1)
    q = np.empty((Rb.shape[0], 4))
    r = Rb
    for case in range(4):
        m = k == case
        if not np.any(m):
            continue
        rr = r[m]
        if case == 0:
            s = 2.0 * np.sqrt(1.0 + d[m, 0])
            q[m] = np.stack([0.25 * s, (rr[:, 2, 1] - rr[:, 1, 2]) / s,
                             (rr[:, 0, 2] - rr[:, 2, 0]) / s, (rr[:, 1, 0] - rr[:, 0, 1]) / s], 1)
        elif case == 1:
            s = 2.0 * np.sqrt(1.0 + rr[:, 0, 0] - rr[:, 1, 1] - rr[:, 2, 2])
            q[m] = np.stack([(rr[:, 2, 1] - rr[:, 1, 2]) / s, 0.25 * s,
                             (rr[:, 0, 1] + rr[:, 1, 0]) / s, (rr[:, 0, 2] + rr[:, 2, 0]) / s], 1)
        elif case == 2:
            s = 2.0 * np.sqrt(1.0 + rr[:, 1, 1] - rr[:, 0, 0] - rr[:, 2, 2])
            q[m] = np.stack([(rr[:, 0, 2] - rr[:, 2, 0]) / s, (rr[:, 0, 1] + rr[:, 1, 0]) / s,
                             0.25 * s, (rr[:, 1, 2] + rr[:, 2, 1]) / s], 1)
        else:
            s = 2.0 * np.sqrt(1.0 + rr[:, 2, 2] - rr[:, 0, 0] - rr[:, 1, 1])
            q[m] = np.stack([(rr[:, 1, 0] - rr[:, 0, 1]) / s, (rr[:, 0, 2] + rr[:, 2, 0]) / s,
                             (rr[:, 1, 2] + rr[:, 2, 1]) / s, 0.25 * s], 1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0.0] *= -1.0
    return q[0] if single else q


def exp_coefficients(t2):
    """(cos(t/2), sin(t/2)/t) for t^2 = ``t2`` (rad^2); a series below 1e-8 (exact to rounding)."""
    if t2 < 1e-8:
        return 1.0 - t2 / 8.0 + t2 * t2 / 384.0, 0.5 - t2 / 48.0 + t2 * t2 / 3840.0
    t = math.sqrt(t2)
    return math.cos(0.5 * t), math.sin(0.5 * t) / t


def quaternion_from_rotation_vector(rv):
    """``exp`` of a rotation vector (rad): angle |rv| about rv/|rv| -> unit quaternion.

    ``(cos(|rv|/2), sin(|rv|/2) rv/|rv|)``, with a Taylor series near zero.
    """
    if _is_scalar(rv):
        x, y, z = rv
        w, s = exp_coefficients(x * x + y * y + z * z)
        return (w, s * x, s * y, s * z)
    rv = check_vector(rv, 'quaternion_from_rotation_vector', 'rv')
    t2 = np.sum(rv * rv, axis=-1)
    t = np.sqrt(t2)
    small = t2 < 1e-8
    with np.errstate(invalid='ignore', divide='ignore'):
        s = np.where(small, 0.5 - t2 / 48.0 + t2 * t2 / 3840.0, np.sin(0.5 * t) / t)
    w = np.where(small, 1.0 - t2 / 8.0 + t2 * t2 / 384.0, np.cos(0.5 * t))
    return np.concatenate([w[..., None], s[..., None] * rv], axis=-1)


def rotation_vector_from_quaternion(q):
    """``log`` map: unit quaternion -> rotation vector (rad), angle in [0, pi]."""
    if _is_scalar(q):
        w, x, y, z = scalar_quaternion(q, 'rotation_vector_from_quaternion')
        if w < 0.0:
            w, x, y, z = -w, -x, -y, -z
        s = math.sqrt(x * x + y * y + z * z)
        if s < 1e-8:
            k = 2.0 / w * (1.0 + s * s / (6.0 * w * w))
        else:
            k = 2.0 * math.atan2(s, w) / s
        return (k * x, k * y, k * z)
    q = check_quaternion(q, 'rotation_vector_from_quaternion')
    q = np.where((q[..., :1] < 0.0), -q, q)
    w = q[..., 0]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    with np.errstate(invalid='ignore', divide='ignore'):
        k = np.where(s < 1e-8, 2.0 / w * (1.0 + s * s / (6.0 * w * w)), 2.0 * np.arctan2(s, w) / s)
    return k[..., None] * v


def quaternion_exp(q):
    """Exponential of a general quaternion: ``e^w (cos|v|, sin|v| v/|v|)``."""
    w, x, y, z = (float(c) for c in check_array(q, (4,), 'quaternion_exp', 'q'))
    n = math.sqrt(x * x + y * y + z * z)
    e = math.exp(w)
    s = e * (math.sin(n) / n if n > 1e-8 else 1.0 - n * n / 6.0)
    return (e * math.cos(n), s * x, s * y, s * z)


def quaternion_log(q):
    """Logarithm of a non-zero quaternion: ``(ln|q|, acos(w/|q|) v/|v|)``."""
    w, x, y, z = (float(c) for c in check_array(q, (4,), 'quaternion_log', 'q'))
    qn = math.sqrt(w * w + x * x + y * y + z * z)
    if qn == 0.0:
        raise InvalidInputError('quaternion_log: the zero quaternion has no logarithm')
    n = math.sqrt(x * x + y * y + z * z)
    a = math.atan2(n, w)
    k = a / n if n > 1e-12 else 1.0 / qn
    return (math.log(qn), k * x, k * y, k * z)


def slerp(q0, q1, t):
    """Spherical linear interpolation on the short arc; t in [0, 1] (0 -> q0, 1 -> q1).

    Returns a tuple for scalar t and tuple inputs, an (N, 4) array for array t.
    """
    a = scalar_quaternion(q0, 'slerp', 'q0')
    b = scalar_quaternion(q1, 'slerp', 'q1')
    d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if d < 0.0:
        b = (-b[0], -b[1], -b[2], -b[3])
        d = -d
    # Relative rotation r = a* b, then a (x) r^t via its rotation vector: exact at small angles.
    r = multiply(conjugate(a), b)
    rv = rotation_vector_from_quaternion(r)
    if np.ndim(t) == 0:
        t = float(t)
        return multiply(a, quaternion_from_rotation_vector((t * rv[0], t * rv[1], t * rv[2])))
    t = np.asarray(t, dtype=float)
    steps = quaternion_from_rotation_vector(t[:, None] * np.asarray(rv))
    return multiply_arrays(np.asarray(a)[None, :], steps)


def angle_between(q1, q2):
    """Sign-invariant attitude distance (rad, in [0, pi]): ``2 atan2(|v|, |w|)`` of q1* q2."""
    if _is_scalar(q1) and _is_scalar(q2):
        a = scalar_quaternion(q1, 'angle_between', 'q1')
        b = scalar_quaternion(q2, 'angle_between', 'q2')
        w, x, y, z = multiply(conjugate(a), b)
        return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))
    a = check_quaternion(q1, 'angle_between', 'q1')
    b = check_quaternion(q2, 'angle_between', 'q2')
    r = multiply_arrays(a * np.array([1.0, -1.0, -1.0, -1.0]), b)
    return 2.0 * np.arctan2(np.linalg.norm(r[..., 1:], axis=-1), np.abs(r[..., 0]))
