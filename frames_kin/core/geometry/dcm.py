# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Rotation matrices / DCM (seed 000 "Matriz de rotação", seed 001 "Representações").

``R_a_b`` maps b-coordinates to a-coordinates (``u_a = R_a_b @ u_b``); its columns are b's
axes in a. ``R_a_c = R_a_b @ R_b_c``; the inverse is the transpose.
"""
import math

import numpy as np

from .checks import check_array, check_matrix, check_vector, ROTATION_TOLERANCE
from ..errors import InvalidInputError, NotRotationMatrixError

__all__ = [
    'apply_chain', 'cayley_from_matrix', 'compose', 'compose_24', 'elementary', 'inverse',
    'is_rotation_matrix', 'matrix_from_cayley', 'nearest_rotation', 'orthonormality_error',
    'orthonormalize', 'rotate_skew', 'rotate_tensor', 'rx', 'ry', 'rz',
]


def orthonormality_error(R):
    """``max|R^T R - I|`` (and a batch of them for (N, 3, 3))."""
    R = check_array(R, (3, 3), 'orthonormality_error', 'R')
    return np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-1, -2))


def is_rotation_matrix(R, tolerance=ROTATION_TOLERANCE):
    """True when R is finite, 3x3, orthonormal and has det +1 within ``tolerance``."""
    try:
        check_matrix(R, 'is_rotation_matrix', tolerance=tolerance)
    except InvalidInputError:
        return False
    return True


def rx(angle):
    """Active rotation about X by ``angle`` (rad): ``R_a_b`` of b turned by angle about x_a."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(angle):
    """Active rotation about Y by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(angle):
    """Active rotation about Z by ``angle`` (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def elementary(axis, angle):
    """Active rotation about axis 0/1/2 (or 'x'/'y'/'z') by ``angle`` (rad)."""
    i = 'xyz'.index(axis.lower()) if isinstance(axis, str) else int(axis)
    return (rx, ry, rz)[i](angle)


def compose(*Rs):
    """``R_1 @ R_2 @ ... @ R_n`` (e.g. ``compose(R_a_b, R_b_c) = R_a_c``)."""
    out = check_matrix(Rs[0], 'compose', 'R[0]')
    for i, R in enumerate(Rs[1:], 1):
        out = out @ check_matrix(R, 'compose', f'R[{i}]')
    return out


def compose_24(A, B):
    """``A @ B`` with 24 multiplications (seed 001): two columns, the third by cross product.

    Exact only for rotation matrices (it relies on c3 = c1 x c2).
    """
    A = check_matrix(A, 'compose_24', 'A')
    B = check_matrix(B, 'compose_24', 'B')
    c1 = A @ B[..., :, 0]
    c2 = A @ B[..., :, 1]
    return np.stack([c1, c2, np.cross(c1, c2)], axis=-1)


def apply_chain(Rs, v):
    """Apply ``R_1 R_2 ... R_n`` to one vector right to left: 9n multiplications, not 27(n-1)+9."""
    v = check_vector(v, 'apply_chain', 'v')
    for R in reversed(Rs):
        v = check_matrix(R, 'apply_chain') @ v
    return v


def inverse(R):
    """``R^-1 = R^T`` (``R_b_a`` from ``R_a_b``)."""
    return np.swapaxes(check_matrix(R, 'inverse'), -1, -2)


def rotate_skew(R_a_b, S_b):
    """Skew matrix in new coordinates: ``~w_a = R_a_b ~w_b R_b_a``."""
    R = check_matrix(R_a_b, 'rotate_skew', 'R_a_b')
    return R @ check_array(S_b, (3, 3), 'rotate_skew', 'S_b') @ np.swapaxes(R, -1, -2)


def rotate_tensor(R_a_b, J_b):
    """Symmetric tensor (e.g. inertia) in new coordinates: ``J_a = R_a_b J_b R_b_a``."""
    R = check_matrix(R_a_b, 'rotate_tensor', 'R_a_b')
    return R @ check_array(J_b, (3, 3), 'rotate_tensor', 'J_b') @ np.swapaxes(R, -1, -2)


def orthonormalize(R, *, method='gram_schmidt'):
    """Re-orthonormalise a drifted DCM.

    ``gram_schmidt`` (the deck's choice: keeps the first column's direction, then the second
    in the plane of the first two) or ``svd`` (the nearest rotation in the Frobenius norm).
    """
    if method == 'svd':
        return nearest_rotation(R)
    if method != 'gram_schmidt':
        raise InvalidInputError(f"orthonormalize: method must be 'gram_schmidt' or 'svd', got {method!r}")
    M = check_array(R, (3, 3), 'orthonormalize', 'R')
    c1 = M[..., :, 0]
    c1 = c1 / np.linalg.norm(c1, axis=-1, keepdims=True)
    c2 = M[..., :, 1] - np.sum(M[..., :, 1] * c1, axis=-1, keepdims=True) * c1
    c2 = c2 / np.linalg.norm(c2, axis=-1, keepdims=True)
    c3 = np.cross(c1, c2)
    out = np.stack([c1, c2, c3], axis=-1)
    if not np.all(np.isfinite(out)):
        raise NotRotationMatrixError('orthonormalize: R has dependent first two columns')
    return out


def nearest_rotation(M):
    """The rotation closest to M (Frobenius norm): ``U diag(1, 1, det(U V^T)) V^T``."""
    M = check_array(M, (3, 3), 'nearest_rotation', 'M')
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt))
    D = np.ones(M.shape[:-2] + (3,))
    D[..., 2] = d
    return (U * D[..., None, :]) @ Vt


def matrix_from_cayley(s):
    """Cayley's formula: ``R = (I - S)^-1 (I + S)`` for ``S = ~s`` (any 3-vector s)."""
    s = check_vector(s, 'matrix_from_cayley', 's')
    from .vectors import skew
    S = skew(s)
    eye = np.eye(3)
    return np.linalg.solve(eye - S, eye + S)


def cayley_from_matrix(R):
    """Inverse Cayley: s with ``~s = (R - I)(R + I)^-1``; undefined for 180-degree rotations."""
    R = check_matrix(R, 'cayley_from_matrix')
    eye = np.eye(3)
    P = R + eye
    if np.any(np.abs(np.linalg.det(P)) < 1e-12):
        raise InvalidInputError('cayley_from_matrix: R is a 180-degree rotation; its Cayley '
                                'parameters are infinite')
    # (R - I)(R + I)^-1 = solve((R + I)^T, (R - I)^T)^T
    S = np.swapaxes(np.linalg.solve(np.swapaxes(P, -1, -2), np.swapaxes(R - eye, -1, -2)), -1, -2)
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], axis=-1)
