# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``imu/data``: the input message with the orientation of the IMU's frame in
``imu_data_world_frame`` (REP-145) and its covariance.

Orientation: ``q_W_world (x) q_frd_ned (x) q_body_sensor`` when both ends are static (the
usual case), else a lookup at the sample's stamp; None when the path is not known (the
message then goes out with ``orientation_covariance[0] = -1``, REP-145's "no orientation").
Covariance: ``orientation_stddev``^2 on the diagonal with correction off, the filter's own
inclination and heading variances with it on (``aiding.orientation_variances``).
"""
import numpy as np

from ..attitude.aiding import orientation_variances
from ..errors import FramesKinError
from ..geometry.quaternion import multiply_arrays, multiply_tuples

__all__ = ['ImuDataOrientation', 'UNKNOWN', 'covariance', 'covariance_rows']

#: The orientation (x, y, z, w) and covariance of an orientation that is not known.
UNKNOWN = ((0.0, 0.0, 0.0, 1.0), (-1.0,) + (0.0,) * 8)


class ImuDataOrientation:
    """The orientation rule of ``imu/data`` for one tree and parameter set."""

    def __init__(self, tree, p):
        """``p``: the node's parameters (world_frame, imu_data_world_frame)."""
        self.tree, self.world, self.W = tree, p['world_frame'], p['imu_data_world_frame']
        self._version, self._q_W = None, None

    def _q_W_world(self):
        # cached until the tree changes; None when the path is not static
        if self._version != self.tree.version:
            self._version = self.tree.version
            self._q_W = (self.tree.lookup(self.W, self.world).q
                         if self.tree.is_static(self.W, self.world) else None)
        return self._q_W

    def q(self, q_frd_ned, q_body_sensor, static_mount, frame, stamp_ns):
        """(w, x, y, z) of the sensor frame in ``imu_data_world_frame``, or None."""
        try:
            q_W = self._q_W_world()
            if q_W is not None and static_mount:
                return multiply_tuples(multiply_tuples(q_W, q_frd_ned), q_body_sensor)
            return self.tree.lookup(self.W, frame, stamp_ns).q
        except FramesKinError:
            return None

    def rows(self, q_frd_ned, q_body_sensor):
        """(N, 4) of (N, 4) attitudes and static mountings (FramesKinError when the world end
        is not static: the replay's tree has static edges only)."""
        q_W = self._q_W_world()
        if q_W is None:
            raise FramesKinError(f'imu_data_world_frame {self.W!r}: not a static frame of world_frame '
                                 f'{self.world!r}')
        return multiply_arrays(multiply_arrays(np.asarray(q_W)[None, :], q_frd_ned), q_body_sensor)


def covariance(stddev, orientation_stddev):
    """The 9 values of ``orientation_covariance``: from the filter's (inclination, heading)
    1-sigma in rad, or ``orientation_stddev`` rad on each axis when ``stddev`` is None."""
    if stddev is None:
        vx = vy = vz = orientation_stddev ** 2
    else:                      # orientation_variances for one sample, without numpy (it squares as x * x)
        si, sh = stddev
        vx = vy = si * si
        vz = sh * sh
    return (vx, 0.0, 0.0, 0.0, vy, 0.0, 0.0, 0.0, vz)


def covariance_rows(stddev, orientation_stddev, n):
    """(n, 9) ``covariance`` rows; ``stddev`` (n, 2) or None."""
    out = np.zeros((n, 9))
    if stddev is None:
        out[:, [0, 4, 8]] = orientation_stddev ** 2
    else:
        out[:, [0, 4, 8]] = orientation_variances(stddev)
    return out
