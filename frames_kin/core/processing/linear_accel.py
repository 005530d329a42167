# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``imu/linear_acceleration`` and ``imu/linear_acceleration_world``: the specific force with
gravity taken out, published with correction on (``gravity``, ``gravity_mag``).

The IMU reads the specific force ``f = a - g`` (at rest +|g| up, as sensor_msgs/Imu has it), so
the linear acceleration in the sensor's frame s is ``a_s = f_s + R_s_ned g_ned`` with
``g_ned = (0, 0, STANDARD_GRAVITY)`` (down) and ``q_s_ned = q_frd_ned (x) q_body_sensor``: the
filter's attitude and the mounting the sample was rotated with. In the world it is
``a_W = R_W_s a_s`` with the imu/data orientation ``q_W_s`` (``imu_data_world_frame``, REP-145),
so that the two topics and imu/data agree. A non-finite specific force gives no output (the
attitude is still published: the filter counts it as ``accel_missing``).
"""
import math

import numpy as np

from .mounting import rotate, rotate_rows
from ..geometry.earth import STANDARD_GRAVITY
from ..geometry.quaternion import multiply_arrays, multiply_tuples

__all__ = ['LinearAccel']


class LinearAccel:
    """The linear acceleration rule for one parameter set; ``on`` says whether it publishes."""

    def __init__(self, p):
        """``p``: the node's parameters (correction, imu_data_world_frame)."""
        self.on = p['correction'] != 'none'
        self.world_frame = p['imu_data_world_frame']

    @staticmethod
    def sensor(q_frd_ned, q_body_sensor, f_sensor):
        """(x, y, z) m/s^2 in the sensor's frame, or None for a non-finite specific force
        ``f_sensor`` (m/s^2, that frame)."""
        fx, fy, fz = f_sensor
        if not math.isfinite(fx + fy + fz):
            return None
        w, x, y, z = multiply_tuples(q_frd_ned, q_body_sensor)
        g = STANDARD_GRAVITY       # R_s_ned (0, 0, g): g times the last row of R_ned_s
        return (fx + g * 2.0 * (x * z - w * y),
                fy + g * 2.0 * (y * z + w * x),
                fz + g * (1.0 - 2.0 * (x * x + y * y)))

    @staticmethod
    def world(q_W_sensor, a_sensor):
        """``a_sensor`` in ``imu_data_world_frame`` through imu/data's orientation ``q_W_sensor``."""
        return rotate(q_W_sensor, a_sensor)

    @staticmethod
    def rows(q_frd_ned, q_body_sensor, f_sensor):
        """``sensor`` of (N, 4), (N, 4), (N, 3): ((N, 3), (N,) finite); rows not finite hold NaN."""
        w, x, y, z = (multiply_arrays(q_frd_ned, q_body_sensor)[:, k] for k in range(4))
        g = STANDARD_GRAVITY
        a = np.stack([f_sensor[:, 0] + g * 2.0 * (x * z - w * y),
                      f_sensor[:, 1] + g * 2.0 * (y * z + w * x),
                      f_sensor[:, 2] + g * (1.0 - 2.0 * (x * x + y * y))], axis=1)
        return a, np.isfinite(f_sensor.sum(axis=1))

    @staticmethod
    def world_rows(q_W_sensor, a_sensor):
        """``world`` of (N, 4) and (N, 3)."""
        return rotate_rows(q_W_sensor, a_sensor)
