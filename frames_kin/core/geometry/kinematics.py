# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Kinematics of moving frames (seed 000): angular-velocity algebra, the transport (Coriolis)
theorem, Earth rate, and DCM/Euler kinematics.

All vectors of one call are in the same coordinates (any frame). ``w_b_a``: angular velocity
of frame b relative to a (rad/s); ``p_C_B``: position of point C relative to point B (m);
``v_C_b``: velocity of C seen from frame b (m/s); ``a_C_b``: its acceleration (m/s^2).
"""
import math

import numpy as np

from .checks import check_matrix, check_vector
from .vectors import cross

__all__ = ['EARTH_RATE', 'acceleration_terms', 'add_angular_velocities',
           'body_rate_relative_to_ned', 'dcm_derivative', 'earth_rate_ned',
           'reverse_angular_velocity', 'transport_derivative', 'velocity_in_frame']

#: WGS-84 Earth rotation rate, rad/s.
EARTH_RATE = 7.2921150e-5


def _v(x, name, where):
    if type(x) is tuple or type(x) is list:
        return x
    return check_vector(x, where, name)


def _add(*vs):
    if all(type(v) is tuple or type(v) is list for v in vs):
        return tuple(sum(c) for c in zip(*vs))
    return sum(np.asarray(v, dtype=float) for v in vs)


def _cross(u, v):
    if (type(u) is tuple or type(u) is list) and (type(v) is tuple or type(v) is list):
        return cross(u, v)
    return np.cross(np.asarray(u, dtype=float), np.asarray(v, dtype=float))


def _scale(k, v):
    if type(v) is tuple or type(v) is list:
        return tuple(k * c for c in v)
    return k * np.asarray(v, dtype=float)


def add_angular_velocities(w_a_b, w_b_c):
    """``w_a_c = w_a_b + w_b_c`` (seed 000, "Adição")."""
    return _add(_v(w_a_b, 'w_a_b', 'add_angular_velocities'),
                _v(w_b_c, 'w_b_c', 'add_angular_velocities'))


def reverse_angular_velocity(w_a_b):
    """``w_b_a = -w_a_b``."""
    return _scale(-1.0, _v(w_a_b, 'w_a_b', 'reverse_angular_velocity'))


def transport_derivative(D_b_u, w_b_a, u):
    """Transport theorem: ``D_a(u) = D_b(u) + w_b_a x u``."""
    return _add(D_b_u, _cross(w_b_a, u))


def velocity_in_frame(v_C_b, v_B_a, w_b_a, p_C_B):
    """Velocity of point C seen from a, b moving: ``v_C_a = v_B_a + v_C_b + w_b_a x p_C_B``."""
    return _add(v_B_a, v_C_b, _cross(w_b_a, p_C_B))


def acceleration_terms(a_C_b, a_B_a, alpha_b_a, w_b_a, v_C_b, p_C_B):
    """The five terms of the acceleration of C seen from a (seed 000), and their sum.

    Returns a dict: ``relative`` a_C_b, ``transport_linear`` a_B_a, ``transport_angular``
    alpha_b_a x p_C_B, ``coriolis`` 2 w_b_a x v_C_b, ``centripetal`` w_b_a x (w_b_a x p_C_B),
    ``total`` their sum.
    """
    terms = {
        'relative': a_C_b,
        'transport_linear': a_B_a,
        'transport_angular': _cross(alpha_b_a, p_C_B),
        'coriolis': _scale(2.0, _cross(w_b_a, v_C_b)),
        'centripetal': _cross(w_b_a, _cross(w_b_a, p_C_B)),
    }
    terms['total'] = _add(*terms.values())
    return terms


def earth_rate_ned(latitude):
    """``w_e_i`` in NED coordinates at geodetic latitude (rad): ``Omega (cos L, 0, -sin L)``."""
    return (EARTH_RATE * math.cos(latitude), 0.0, -EARTH_RATE * math.sin(latitude))


def body_rate_relative_to_ned(w_frd_i, q_frd_ned, latitude):
    """``w_frd_ned = w_frd_i - R_frd_ned w_ned_i`` (frd coordinates, transport rate neglected).

    ``w_frd_i`` is what a gyro measures; ``q_frd_ned`` the current attitude.
    """
    from .quaternion import conjugate, rotate_vector
    w_e = earth_rate_ned(latitude)
    w_e_frd = rotate_vector(conjugate(tuple(q_frd_ned)), w_e)
    return (w_frd_i[0] - w_e_frd[0], w_frd_i[1] - w_e_frd[1], w_frd_i[2] - w_e_frd[2])


def dcm_derivative(R_frd_ned, w_frd_ned_frd):
    """``dR_frd_ned/dt = -~w R_frd_ned`` (seed 000, skew row 3 corrected to [-wy, wx, 0])."""
    from .vectors import skew
    R = check_matrix(R_frd_ned, 'dcm_derivative', 'R_frd_ned')
    return -skew(check_vector(w_frd_ned_frd, 'dcm_derivative', 'w')) @ R
