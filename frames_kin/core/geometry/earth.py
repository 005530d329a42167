# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""WGS-84 Earth frames: geodetic -> ECEF position and the NED axes in ECEF."""
import math

from .quaternion import quaternion_from_matrix

__all__ = ['STANDARD_GRAVITY', 'WGS84_A', 'WGS84_F', 'R_ecef_ned', 'R_ecef_ned_quaternion', 'ecef_from_geodetic']

WGS84_A = 6378137.0                # m, semi-major axis
WGS84_F = 1.0 / 298.257223563      # flattening
_E2 = WGS84_F * (2.0 - WGS84_F)
#: m/s^2, standard gravity (the CGPM's g_n): the one |g| of the package (simulation, imu/linear_acceleration)
STANDARD_GRAVITY = 9.80665


def ecef_from_geodetic(lat, lon, alt):
    """ECEF position (m) of geodetic latitude, longitude (rad) and ellipsoidal height (m)."""
    s, c = math.sin(lat), math.cos(lat)
    n = WGS84_A / math.sqrt(1.0 - _E2 * s * s)
    return ((n + alt) * c * math.cos(lon), (n + alt) * c * math.sin(lon),
            (n * (1.0 - _E2) + alt) * s)


def R_ecef_ned(lat, lon):
    """``R_ecef_ned``: columns are north, east, down at (lat, lon) in ECEF coordinates."""
    sl, cl = math.sin(lat), math.cos(lat)
    so, co = math.sin(lon), math.cos(lon)
    return ((-sl * co, -so, -cl * co), (-sl * so, co, -cl * so), (cl, 0.0, -sl))


def R_ecef_ned_quaternion(lat, lon):
    """``q_ecef_ned`` (w, x, y, z): the orientation of NED in ECEF."""
    return quaternion_from_matrix(R_ecef_ned(lat, lon), check=False)
