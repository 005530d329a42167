# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The rules of the node's services, without ROS: a transform_vector request checked and
answered through the frame tree, a set_attitude request turned into ``q_frd_ned``. Each raises
FramesKinError, ValueError or OverflowError with the text the answer carries
(``errors.error_code`` gives its code)."""
import math

from ..geometry.checks import QUATERNION_NORM_TOLERANCE
from ..geometry.euler import quaternion_from_euler321

__all__ = ['requested_attitude', 'transform']

#: builtin_interfaces/Time's range (int32 seconds, nanoseconds below 1e9), ns
_TIME_MIN_NS, _TIME_MAX_NS = -2 ** 31 * 1_000_000_000, (2 ** 31 - 1) * 1_000_000_000 + 999_999_999


def transform(tree, source, target, kind, vec, pt, stamp):
    """(result, stamp used) of one transform_vector request: ``kind`` 0 POINT, 1 VECTOR, 2
    VELOCITY (``pt`` its point), ``vec`` in ``source`` coordinates, ``stamp`` ns (0: the latest)."""
    if kind > 2:
        raise ValueError(f'kind {kind} is not POINT (0), VECTOR (1) or VELOCITY (2)')
    fin = math.isfinite
    if not (fin(vec[0]) and fin(vec[1]) and fin(vec[2])):
        raise ValueError('vector holds a non-finite value')
    # `point` is read for VELOCITY only, so only then must it be finite
    if kind == 2 and not (fin(pt[0]) and fin(pt[1]) and fin(pt[2])):
        raise ValueError('point holds a non-finite value')
    if kind == 0:
        out = tree.transform_point(target, source, vec, stamp)
    elif kind == 1:
        out = tree.transform_vector(target, source, vec, stamp)
    else:
        out = tree.transform_velocity(target, source, vec, pt, stamp)
    if not abs(out[0]) + abs(out[1]) + abs(out[2]) < math.inf:
        raise ValueError('the result overflowed (values too large)')
    used = stamp or tree.latest_stamp(target, source)
    if not _TIME_MIN_NS <= used <= _TIME_MAX_NS:      # a static pair echoes any request stamp
        raise ValueError(f'stamp {used} ns is outside builtin_interfaces/Time (int32 seconds)')
    return out, used


def requested_attitude(mode, q_xyzw, euler_deg):
    """``q_frd_ned`` (w, x, y, z) of a set_attitude request: mode 0 the quaternion (ROS order x,
    y, z, w; unit within QUATERNION_NORM_TOLERANCE, normalised), mode 1 the 3-2-1 Euler degrees."""
    if mode == 0:
        x, y, z, w = q_xyzw
        q = (w, x, y, z)
        n = math.sqrt(sum(c * c for c in q))
        if not abs(n - 1.0) <= QUATERNION_NORM_TOLERANCE:
            raise ValueError(f'orientation norm {n:.6g} is not within {QUATERNION_NORM_TOLERANCE:g} of 1')
        return tuple(c / n for c in q)
    if mode == 1:
        if not all(math.isfinite(x) for x in euler_deg):
            raise ValueError('euler_deg holds a non-finite value')
        return quaternion_from_euler321(*(math.radians(x) for x in euler_deg))
    raise ValueError(f'mode {mode} is not QUATERNION (0) or EULER_DEG (1)')
