# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Homogeneous transforms and operators (seed 001).

``T_a_b = [[R_a_b, p_a_borg], [0, 0, 0, 1]]`` maps points: ``p_a = T_a_b p_b``.
Points get rotation and translation; free vectors (velocity, force, moment, angular
velocity, directions) get the rotation only: ``transform_point`` vs ``transform_vector``.
Arrays: (4, 4) or (N, 4, 4); points/vectors (3,) or (N, 3).
"""
import numpy as np

from .checks import check_array, check_matrix, check_vector, ROTATION_TOLERANCE
from ..errors import InvalidInputError, NotTransformError

__all__ = ['check_transform', 'compose_transforms', 'invert_transform', 'rotation_operator',
           'solve_transform_equation', 'transform_from', 'transform_operator',
           'transform_point', 'transform_vector', 'translation_operator']


def check_transform(T, where='check_transform', name='T', tolerance=ROTATION_TOLERANCE):
    """Finite rigid transform(s): rotation block, bottom row exactly (0, 0, 0, 1)."""
    T = check_array(T, (4, 4), where, name)
    if np.any(T[..., 3, :] != np.array([0.0, 0.0, 0.0, 1.0])):
        raise NotTransformError(f'{where}: {name} bottom row must be [0, 0, 0, 1], '
                                f'got {T[..., 3, :].tolist()}')
    try:
        check_matrix(T[..., :3, :3], where, f'{name} rotation block', tolerance)
    except InvalidInputError as exc:
        raise NotTransformError(str(exc)) from None
    return T


def transform_from(R_a_b, p_a_borg):
    """``T_a_b`` from the rotation ``R_a_b`` and the origin of b in a (``p_a_borg``)."""
    R = check_matrix(R_a_b, 'transform_from', 'R_a_b')
    p = check_vector(p_a_borg, 'transform_from', 'p_a_borg')
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


#: Operators use the same matrices as descriptions (seed 001: "the same mathematics").
transform_operator = transform_from


def invert_transform(T_a_b):
    """``T_b_a`` from structure: ``[[R^T, -R^T p], [0, 1]]`` (never a general 4x4 inverse)."""
    T = check_transform(T_a_b, 'invert_transform', 'T_a_b')
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum('...ij,...j->...i', Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def compose_transforms(*Ts):
    """``T_1 T_2 ... T_n``: ``compose_transforms(T_a_b, T_b_c) = T_a_c``.

    From structure: ``R = R_a_b R_b_c``, ``p = R_a_b p_b_corg + p_a_borg``.
    """
    out = check_transform(Ts[0], 'compose_transforms', 'T[0]')
    for i, T in enumerate(Ts[1:], 1):
        T = check_transform(T, 'compose_transforms', f'T[{i}]')
        R = out[..., :3, :3]
        nxt = np.zeros(np.broadcast_shapes(out.shape, T.shape))
        nxt[..., :3, :3] = R @ T[..., :3, :3]
        nxt[..., :3, 3] = np.einsum('...ij,...j->...i', R, T[..., :3, 3]) + out[..., :3, 3]
        nxt[..., 3, 3] = 1.0
        out = nxt
    return out


def transform_point(T_a_b, p_b):
    """A position: ``p_a = R_a_b p_b + p_a_borg``."""
    T = check_transform(T_a_b, 'transform_point', 'T_a_b')
    p = check_vector(p_b, 'transform_point', 'p_b')
    return np.einsum('...ij,...j->...i', T[..., :3, :3], p) + T[..., :3, 3]


def transform_vector(T_a_b, v_b):
    """A free vector (direction, velocity, force, moment, angular velocity): ``v_a = R_a_b v_b``."""
    T = check_transform(T_a_b, 'transform_vector', 'T_a_b')
    v = check_vector(v_b, 'transform_vector', 'v_b')
    return np.einsum('...ij,...j->...i', T[..., :3, :3], v)


def translation_operator(direction, distance=None):
    """``D_Q(q)``: moves points by ``distance`` along ``direction`` (or by the vector itself)."""
    d = check_vector(direction, 'translation_operator', 'direction')
    if distance is not None:
        n = np.linalg.norm(d)
        if n == 0.0:
            raise InvalidInputError('translation_operator: a zero direction has no unit vector')
        d = d / n * float(distance)
    T = np.eye(4)
    T[:3, 3] = d
    return T


def rotation_operator(axis, angle):
    """``R_K(theta)`` as a 4x4 operator: rotates points about an axis through the origin."""
    from .angle_axis import matrix_from_axis_angle
    T = np.eye(4)
    T[:3, :3] = matrix_from_axis_angle(axis, angle)
    return T


def solve_transform_equation(lhs, rhs):
    """Solve ``prod(lhs) = prod(rhs)`` for the one entry given as ``None``.

    E.g. ``U_T_D = U_T_A A_T_D = U_T_B B_T_C C_T_D``: ``solve_transform_equation(
    [T_U_A, T_A_D], [T_U_B, None, T_C_D])`` returns ``T_B_C``. Inverses come from structure.
    """
    lhs, rhs = list(lhs), list(rhs)
    holes = [('l', i) for i, T in enumerate(lhs) if T is None] + \
            [('r', i) for i, T in enumerate(rhs) if T is None]
    if len(holes) != 1:
        raise InvalidInputError('solve_transform_equation: exactly one unknown (None) is needed, '
                                f'got {len(holes)}')
    side, i = holes[0]
    known, unknown_side = (rhs, lhs) if side == 'l' else (lhs, rhs)
    eye = np.eye(4)
    other = compose_transforms(*known) if known else eye
    before = unknown_side[:i]
    after = unknown_side[i + 1:]
    X = other
    if before:
        X = compose_transforms(invert_transform(compose_transforms(*before)), X)
    if after:
        X = compose_transforms(X, invert_transform(compose_transforms(*after)))
    return X
