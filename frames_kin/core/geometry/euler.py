# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Euler (moving-axes, intrinsic) and fixed-angle (extrinsic) sequences: all 24 of seed 001.

``seq`` is three axis letters (``'ZYX'``) or digits (``'321'``); ``extrinsic=False`` (default)
means Euler angles about the moving axes, ``extrinsic=True`` fixed angles. Angles come in the
order of the letters, radians, and the matrix is the active ``R_a_b`` of the rotated frame b:
- intrinsic ``'ZYX'`` (a1, a2, a3): ``R = R_Z(a1) R_Y(a2) R_X(a3)``;
- extrinsic ``'XYZ'`` (a1, a2, a3): ``R = R_Z(a3) R_Y(a2) R_X(a1)`` (seed: R_XYZ(gamma, beta, alpha)).
So ``(ZYX intrinsic, (psi, theta, phi))`` is yaw-pitch-roll 3-2-1 and ``R_ned_frd``.

Ranges: Tait-Bryan middle angle in [-pi/2, pi/2], proper Euler (Z-Y-Z...) middle in [0, pi],
the others in (-pi, pi]. At gimbal lock only one combination is defined: the first intrinsic
angle (the last fixed angle) is set to 0, as the deck does (Z-Y-X at beta = +-90 deg,
Z-Y-Z at beta = 0 and 180 deg).

Inverse conversions use Bernardes & Viollet's quaternion method (2022): atan2/hypot only,
accurate to rounding everywhere, gimbal lock included.
"""
import math

import numpy as np

from .checks import check_array, check_matrix, scalar_quaternion
from .quaternion import matrix_from_quaternion, multiply_arrays, quaternion_from_matrix
from ..errors import GimbalLockError, UnknownSequenceError

__all__ = [
    'SEQUENCES', 'body_rates_from_euler321_rates', 'euler321_from_matrix',
    'euler321_from_quaternion', 'euler321_rates', 'euler_from_matrix', 'euler_from_quaternion',
    'matrix_from_euler', 'matrix_from_euler321', 'parse_sequence', 'quaternion_from_euler',
    'quaternion_from_euler321',
]

#: the 12 axis sequences; each is an Euler set (intrinsic) and a fixed-angle set (extrinsic).
SEQUENCES = ('XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX', 'XYX', 'XZX', 'YXY', 'YZY', 'ZXZ', 'ZYZ')
# Below this the middle angle is taken as exactly at gimbal lock (error <= ~1e-14 there).
_LOCK = 1e-14


def parse_sequence(seq):
    """``'ZYX'``/``'zyx'``/``'321'`` -> axis indices (2, 1, 0); raises UnknownSequenceError."""
    if not isinstance(seq, str) or len(seq) != 3:
        raise UnknownSequenceError(f'sequence must be 3 axes like "ZYX" or "321", got {seq!r}')
    m = {'x': 0, 'y': 1, 'z': 2, '1': 0, '2': 1, '3': 2}
    try:
        axes = tuple(m[c] for c in seq.lower())
    except KeyError:
        raise UnknownSequenceError(f'sequence {seq!r}: axes must be X, Y, Z (or 1, 2, 3)') from None
    if axes[0] == axes[1] or axes[1] == axes[2]:
        raise UnknownSequenceError(f'sequence {seq!r}: consecutive axes must differ; '
                                   f'valid: {", ".join(SEQUENCES)}')
    return axes


def _axis_quat(axis, angle):
    q = [math.cos(0.5 * angle), 0.0, 0.0, 0.0]
    q[axis + 1] = math.sin(0.5 * angle)
    return tuple(q)


def quaternion_from_euler(angles, seq, *, extrinsic=False):
    """Unit quaternion ``q_b_a`` (w, x, y, z) of an Euler/fixed-angle triple (rad).

    Scalar (3,) input gives a tuple; (N, 3) arrays give an (N, 4) array.
    """
    axes = parse_sequence(seq)
    a = check_array(angles, (3,), 'quaternion_from_euler', 'angles')
    if extrinsic:
        axes, a = axes[::-1], a[..., ::-1]
    if a.ndim == 1:
        from .quaternion import multiply
        q = multiply(multiply(_axis_quat(axes[0], a[0]), _axis_quat(axes[1], a[1])),
                     _axis_quat(axes[2], a[2]))
        return tuple(float(c) for c in q)
    qs = []
    for k in range(3):
        q = np.zeros(a.shape[:-1] + (4,))
        q[..., 0] = np.cos(0.5 * a[..., k])
        q[..., axes[k] + 1] = np.sin(0.5 * a[..., k])
        qs.append(q)
    return multiply_arrays(multiply_arrays(qs[0], qs[1]), qs[2])


def matrix_from_euler(angles, seq, *, extrinsic=False):
    """Active rotation matrix ``R_a_b`` of an Euler/fixed-angle triple (rad), (3, 3) or (N, 3, 3)."""
    q = quaternion_from_euler(angles, seq, extrinsic=extrinsic)
    return np.asarray(matrix_from_quaternion(q if isinstance(q, np.ndarray) else tuple(q)))


def _wrap(a):
    return a - 2.0 * math.pi if a > math.pi else (a + 2.0 * math.pi if a <= -math.pi else a)


def _bv_scalar(q, i, j, k):
    """Bernardes-Viollet: extrinsic angles about i, j, k of ``R = R_k R_j R_i``."""
    proper = i == k
    if proper:
        k = 3 - i - j
    eps = (i - j) * (j - k) * (k - i) // 2
    w = q[0]
    vi, vj, vk = q[i + 1], q[j + 1], q[k + 1] * eps
    if proper:
        a, b, c, d = w, vi, vj, vk
    else:
        a, b, c, d = w - vj, vi + vk, vj + w, vk - vi
    hab = math.hypot(a, b)
    hcd = math.hypot(c, d)
    t2 = 2.0 * math.atan2(hcd, hab)
    if hcd < _LOCK * hab:
        t1, t3 = 2.0 * math.atan2(b, a), 0.0
    elif hab < _LOCK * hcd:
        t1, t3 = -2.0 * math.atan2(d, c), 0.0
    else:
        hs, hd = math.atan2(b, a), math.atan2(d, c)
        t1, t3 = hs - hd, hs + hd
    if not proper:
        t3 *= eps
        t2 -= 0.5 * math.pi
    return _wrap(t1), t2, _wrap(t3)


def _bv_batch(q, i, j, k):
    proper = i == k
    if proper:
        k = 3 - i - j
    eps = (i - j) * (j - k) * (k - i) // 2
    w, vi, vj, vk = q[:, 0], q[:, i + 1], q[:, j + 1], q[:, k + 1] * eps
    if proper:
        a, b, c, d = w, vi, vj, vk
    else:
        a, b, c, d = w - vj, vi + vk, vj + w, vk - vi
    hab, hcd = np.hypot(a, b), np.hypot(c, d)
    t2 = 2.0 * np.arctan2(hcd, hab)
    hs, hd = np.arctan2(b, a), np.arctan2(d, c)
    lock0 = hcd < _LOCK * hab
    lockpi = hab < _LOCK * hcd
    t1 = np.where(lock0, 2.0 * hs, np.where(lockpi, -2.0 * hd, hs - hd))
    t3 = np.where(lock0 | lockpi, 0.0, hs + hd)
    if not proper:
        t3 = t3 * eps
        t2 = t2 - 0.5 * np.pi
    t1 = np.where(t1 > np.pi, t1 - 2 * np.pi, np.where(t1 <= -np.pi, t1 + 2 * np.pi, t1))
    t3 = np.where(t3 > np.pi, t3 - 2 * np.pi, np.where(t3 <= -np.pi, t3 + 2 * np.pi, t3))
    return np.stack([t1, t2, t3], axis=-1)


def euler_from_quaternion(q, seq, *, extrinsic=False):
    """Euler/fixed angles (rad, in the order of ``seq``) of a unit quaternion ``q_b_a``."""
    axes = parse_sequence(seq)
    ext = axes if extrinsic else axes[::-1]
    if type(q) is tuple or type(q) is list or np.ndim(q) == 1:
        t = _bv_scalar(scalar_quaternion(tuple(np.asarray(q, dtype=float).tolist())
                                         if not isinstance(q, tuple) else q,
                                         'euler_from_quaternion'), *ext)
        return t if extrinsic else t[::-1]
    from .checks import check_quaternion
    qa = check_quaternion(q, 'euler_from_quaternion')
    t = _bv_batch(qa.reshape(-1, 4), *ext).reshape(qa.shape[:-1] + (3,))
    return t if extrinsic else t[..., ::-1]


def euler_from_matrix(R, seq, *, extrinsic=False):
    """Euler/fixed angles (rad) of a rotation matrix ``R_a_b`` (3, 3) or (N, 3, 3)."""
    R = check_matrix(R, 'euler_from_matrix')
    axes = parse_sequence(seq)
    if R.ndim == 3 and axes == ((0, 1, 2) if extrinsic else (2, 1, 0)):
        rpy = _euler321_matrix_batch(R)                   # yaw-pitch-roll: direct formulas
        return np.ascontiguousarray(rpy.T if extrinsic else rpy[::-1].T)
    q = quaternion_from_matrix(R, check=False)
    if q.ndim == 1:
        q = tuple(float(c) for c in q)
    return euler_from_quaternion(q, seq, extrinsic=extrinsic)


# --- Yaw-pitch-roll 3-2-1: the attitude q_frd_ned, fast scalar paths -------------------------

def quaternion_from_euler321(roll, pitch, yaw):
    """``q_frd_ned`` from roll phi, pitch theta, yaw psi (rad), seed 000's closed form."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def euler321_from_quaternion(q):
    """(roll, pitch, yaw) in rad of ``q_frd_ned``; gimbal lock: yaw = 0 (conventions doc).

    Batch: (N, 4) -> (N, 3) columns roll, pitch, yaw.
    """
    if type(q) is tuple or type(q) is list:
        w, x, y, z = scalar_quaternion(q, 'euler321_from_quaternion')
        a, b, c, d = w - y, x + z, y + w, z - x
        hab = math.hypot(a, b)
        hcd = math.hypot(c, d)
        pitch = 2.0 * math.atan2(hcd, hab) - 0.5 * math.pi
        if hcd < _LOCK * hab:
            return _wrap(2.0 * math.atan2(b, a)), pitch, 0.0
        if hab < _LOCK * hcd:
            return _wrap(-2.0 * math.atan2(d, c)), pitch, 0.0
        hs = math.atan2(b, a)
        hd = math.atan2(d, c)
        return _wrap(hs - hd), pitch, _wrap(hs + hd)
    return euler_from_quaternion(q, 'XYZ', extrinsic=True)


def euler321_from_matrix(R_ned_frd):
    """(roll, pitch, yaw) rad of ``R_ned_frd`` (the seed's DCM ``R_frd_ned`` is its transpose).

    Seed 000's formulas (phi = atan2(r23, r33), theta = -asin(r13), psi = atan2(r12, r11) on
    R_frd_ned) where pitch is moderate; near +-90 deg the half-sum/half-difference form, whose
    inputs stay well conditioned, so the angles rebuild the matrix to rounding.
    """
    if type(R_ned_frd) is tuple or type(R_ned_frd) is list:
        (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R_ned_frd
        ct = math.hypot(m21, m22)
        pitch = math.atan2(-m20, ct)
        if ct > 0.5:
            return math.atan2(m21, m22), pitch, math.atan2(m10, m00)
        return _euler321_near_lock(m01, m02, m11, m12, m21, m22, ct, pitch)
    R = check_matrix(R_ned_frd, 'euler321_from_matrix', 'R_ned_frd')
    if R.ndim == 2:
        return euler321_from_matrix(tuple(tuple(r) for r in R.tolist()))
    return euler_from_matrix(R, 'ZYX')[..., ::-1]


def _euler321_near_lock(m01, m02, m11, m12, m21, m22, ct, pitch):
    # In R_frd_ned terms (r_ij = m_ji): near +90 deg D = phi - psi = atan2(r21 - r32, r22 + r31)
    # and near -90 deg S = phi + psi = atan2(-(r21 + r32), r22 - r31) use O(1) elements; phi
    # itself from r23, r33 (size cos(pitch)) is as accurate as the matrix can tell.
    if pitch > 0.0:
        D = math.atan2(m01 - m12, m11 + m02)
        if ct < _LOCK:
            return _wrap(D), pitch, 0.0
        roll = math.atan2(m21, m22)
        return roll, pitch, _wrap(roll - D)
    S = math.atan2(-(m01 + m12), m11 - m02)
    if ct < _LOCK:
        return _wrap(S), pitch, 0.0
    roll = math.atan2(m21, m22)
    return roll, pitch, _wrap(S - roll)


def _euler321_matrix_batch(R):
    """(3, N) roll, pitch, yaw of R_ned_frd stacks: the scalar path's formulas, vectorised."""
    m = {(i, j): np.ascontiguousarray(R[:, i, j]) for i in range(3) for j in range(3)}
    ct = np.hypot(m[2, 1], m[2, 2])
    pitch = np.arctan2(-m[2, 0], ct)
    roll = np.arctan2(m[2, 1], m[2, 2])
    yaw = np.arctan2(m[1, 0], m[0, 0])
    near = ct <= 0.5
    if np.any(near):
        idx = np.nonzero(near)[0]
        for k in idx.tolist():
            roll[k], pitch[k], yaw[k] = _euler321_near_lock(
                m[0, 1][k], m[0, 2][k], m[1, 1][k], m[1, 2][k], m[2, 1][k], m[2, 2][k], ct[k], pitch[k])
    return np.stack([roll, pitch, yaw])


def matrix_from_euler321(roll, pitch, yaw):
    """``R_ned_frd = Rz(yaw) Ry(pitch) Rx(roll)`` as a tuple of rows (transpose: seed's DCM)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


#: |cos(pitch)| below which Euler-rate kinematics refuse (pitch within ~0.06 deg of +-90).
EULER_RATE_MIN_COS_PITCH = 1e-3


def euler321_rates(roll, pitch, p, q, r, *, min_cos_pitch=EULER_RATE_MIN_COS_PITCH):
    """Euler-angle rates (droll, dpitch, dyaw) rad/s from body rates p, q, r (rad/s, frd).

    Raises GimbalLockError where |cos(pitch)| < ``min_cos_pitch`` (the rates are singular).
    """
    cp = math.cos(pitch)
    if abs(cp) < min_cos_pitch:
        raise GimbalLockError(f'euler321_rates: pitch = {math.degrees(pitch):.4f} deg is within '
                              f'the gimbal-lock band (|cos(pitch)| < {min_cos_pitch:g}); '
                              'Euler-angle kinematics are singular there')
    sr, cr = math.sin(roll), math.cos(roll)
    tp = math.sin(pitch) / cp
    return (p + (sr * q + cr * r) * tp, cr * q - sr * r, (sr * q + cr * r) / cp)


def body_rates_from_euler321_rates(roll, pitch, droll, dpitch, dyaw):
    """Body rates (p, q, r) rad/s from Euler-angle rates (seed 000, "derivadas")."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw)
