# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Angle-axis (equivalent angle-axis, Rodrigues' formula; seed 001).

The axis ``K`` is a unit vector in a's coordinates, the angle theta in rad, right-handed.
``(K, theta)`` and ``(-K, -theta)`` are the same rotation; ``axis_angle_from_matrix`` returns
theta in [0, pi] and ``alternate_axis_angle`` gives the other pair.
"""
import math

import numpy as np

from .checks import check_matrix, check_vector, scalar_vector
from .quaternion import (quaternion_from_matrix, quaternion_from_rotation_vector,
                         rotation_vector_from_quaternion)
from ..errors import InvalidInputError

__all__ = ['alternate_axis_angle', 'axis_angle_from_matrix', 'axis_angle_from_quaternion',
           'matrix_from_axis_angle', 'quaternion_from_axis_angle',
           'transform_about_line']


def _unit_axis(axis, where):
    x, y, z = scalar_vector(axis, where, 'axis')
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        raise InvalidInputError(f'{where}: the axis is the zero vector')
    return x / n, y / n, z / n


def matrix_from_axis_angle(axis, angle):
    """``R_K(theta)`` (Rodrigues): rotation by ``angle`` rad about unit ``axis`` (normalised here)."""
    kx, ky, kz = _unit_axis(axis, 'matrix_from_axis_angle')
    if not math.isfinite(angle):
        raise InvalidInputError(f'matrix_from_axis_angle: angle {angle!r} is not finite')
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return np.array([
        [kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s],
        [kx * ky * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s],
        [kx * kz * v - ky * s, ky * kz * v + kx * s, kz * kz * v + c]])


def quaternion_from_axis_angle(axis, angle):
    """Euler parameters (w, x, y, z) = (cos(theta/2), K sin(theta/2))."""
    k = _unit_axis(axis, 'quaternion_from_axis_angle')
    s = math.sin(0.5 * angle)
    return (math.cos(0.5 * angle), k[0] * s, k[1] * s, k[2] * s)


def axis_angle_from_quaternion(q):
    """(K, theta) with theta in [0, pi]; for theta == 0 the axis is (1, 0, 0) by convention."""
    rv = rotation_vector_from_quaternion(q)
    t = math.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
    if t == 0.0:
        return (1.0, 0.0, 0.0), 0.0
    return (rv[0] / t, rv[1] / t, rv[2] / t), t


def axis_angle_from_matrix(R):
    """(K, theta) of a rotation matrix, theta in [0, pi].

    Through the quaternion (Shepperd), so it stays exact at theta -> 0 (where the deck's
    1/(2 sin theta) fails) and at theta = pi (where r32 - r23 etc. all vanish).
    """
    R = check_matrix(R, 'axis_angle_from_matrix')
    q = quaternion_from_matrix(R, check=False)
    return axis_angle_from_quaternion(tuple(float(c) for c in q))


def alternate_axis_angle(axis, angle):
    """The other representation of the same rotation: ``(-K, -theta)``."""
    x, y, z = scalar_vector(axis, 'alternate_axis_angle', 'axis')
    return (-x, -y, -z), -angle


def transform_about_line(axis, angle, point):
    """``T_A_B`` for frame B turned by ``angle`` about an axis through ``point`` (seed 001).

    ``T_A_B = T_A_A' T_A'_B' T_B'_B`` with A', B' translated to the axis:
    rotation ``R_K(theta)``, translation ``p - R_K(theta) p``.
    """
    p = check_vector(point, 'transform_about_line', 'point')
    R = matrix_from_axis_angle(axis, angle)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p - R @ p
    return T


def rotation_vector_to_matrix(rv):
    """Matrix of a rotation vector (axis * angle, rad)."""
    from .quaternion import matrix_from_quaternion
    return np.asarray(matrix_from_quaternion(quaternion_from_rotation_vector(
        tuple(float(c) for c in check_vector(rv, 'rotation_vector_to_matrix', 'rv')))))
