# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""NED/FRD (aerospace) <-> ENU/FLU (ROS REP-103, REP-145) conversions.

``q_NE = R_enu_ned`` and ``q_BF = R_frd_flu`` are both self-inverse, so one formula serves
both directions: ``q_flu_enu = q_NE (x) q_frd_ned (x) q_BF`` and back.
"""
import math

import numpy as np

from .quaternion import multiply, multiply_arrays

__all__ = ['Q_ENU_NED', 'Q_FRD_FLU', 'euler_enu_from_ned', 'flu_from_frd', 'frd_from_flu',
           'enu_from_ned', 'ned_from_enu', 'q_flu_enu_from_q_frd_ned', 'q_frd_ned_from_q_flu_enu']

_H = math.sqrt(0.5)
#: R_enu_ned as a quaternion: 180 deg about (x + y)/sqrt(2).
Q_ENU_NED = (0.0, _H, _H, 0.0)
#: R_frd_flu as a quaternion: 180 deg about x.
Q_FRD_FLU = (0.0, 1.0, 0.0, 0.0)


def enu_from_ned(v_ned):
    """``v_enu = (v_e, v_n, -v_d)`` for a free vector (or a point relative to a shared origin)."""
    if type(v_ned) is tuple or type(v_ned) is list:
        return (v_ned[1], v_ned[0], -v_ned[2])
    v = np.asarray(v_ned, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


ned_from_enu = enu_from_ned


def flu_from_frd(v_frd):
    """``v_flu = (x, -y, -z)`` of a body vector (rates included)."""
    if type(v_frd) is tuple or type(v_frd) is list:
        return (v_frd[0], -v_frd[1], -v_frd[2])
    v = np.asarray(v_frd, dtype=float)
    return v * np.array([1.0, -1.0, -1.0])


frd_from_flu = flu_from_frd


def q_flu_enu_from_q_frd_ned(q_frd_ned):
    """ROS orientation (FLU body in ENU world) from the aerospace attitude."""
    if type(q_frd_ned) is tuple or type(q_frd_ned) is list:
        w, x, y, z = multiply(multiply(Q_ENU_NED, tuple(q_frd_ned)), Q_FRD_FLU)
        return (w, x, y, z) if w >= 0.0 else (-w, -x, -y, -z)
    q = np.asarray(q_frd_ned, dtype=float)
    out = multiply_arrays(multiply_arrays(np.asarray(Q_ENU_NED), q), np.asarray(Q_FRD_FLU))
    return np.where(out[..., :1] < 0.0, -out, out)


q_frd_ned_from_q_flu_enu = q_flu_enu_from_q_frd_ned


def euler_enu_from_ned(roll, pitch, yaw):
    """3-2-1 angles of q_flu_enu from those of q_frd_ned: roll kept, pitch negated,
    ``yaw_enu = pi/2 - yaw_ned`` (wrapped to (-pi, pi])."""
    y = 0.5 * math.pi - yaw
    y = y - 2.0 * math.pi if y > math.pi else (y + 2.0 * math.pi if y <= -math.pi else y)
    return roll, -pitch, y
