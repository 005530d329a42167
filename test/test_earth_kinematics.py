# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Earth frames, moving-frame kinematics and the ROS frame relations against independent
computations: the ellipsoid's own geometry and finite differences for WGS-84, scipy rotations
and numerical derivatives for the kinematics, numpy's general inverse and products for the
transforms, hand-built axis matrices for ENU/FLU."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig
from frames_kin.core.frames.frames_config import tree_from_config
from frames_kin.core.geometry import kinematics as K, rosframes as RF, transform as T
from frames_kin.core.geometry.earth import ecef_from_geodetic, R_ecef_ned, WGS84_A, WGS84_F

RNG = np.random.default_rng(20261214)
SITES = [(0.0, 0.0), (45.0, 10.0), (-33.9, 151.2), (52.5, -13.4), (-80.0, -120.0), (89.9, 179.0), (10.0, -179.9)]
B = WGS84_A * (1.0 - WGS84_F)               # semi-minor axis


def wxyz(r):
    return tuple(np.roll(r.as_quat(), 1))


# --- WGS-84 -----------------------------------------------------------------------------------

@pytest.mark.parametrize('lat,lon', SITES)
def test_ecef_position_lies_on_the_ellipsoid_along_its_normal(lat, lon):
    # geodetic coordinates by their definition: the surface point satisfies the ellipsoid
    # equation, the surface normal has elevation lat and azimuth lon, and a height moves the
    # point along that normal
    la, lo = math.radians(lat), math.radians(lon)
    p0 = np.array(ecef_from_geodetic(la, lo, 0.0))
    assert (p0[0] ** 2 + p0[1] ** 2) / WGS84_A ** 2 + p0[2] ** 2 / B ** 2 == pytest.approx(1.0, abs=1e-14)
    normal = np.array([p0[0] / WGS84_A ** 2, p0[1] / WGS84_A ** 2, p0[2] / B ** 2])
    normal /= np.linalg.norm(normal)
    up = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    np.testing.assert_allclose(normal, up, atol=1e-14)
    for h in (-400.0, 1234.5, 35786e3):
        np.testing.assert_allclose(np.array(ecef_from_geodetic(la, lo, h)) - p0, h * up, atol=1e-7 * max(1.0, abs(h)))


def test_ecef_of_published_points():
    # the equator at the prime meridian is (a, 0, 0); a pole is (0, 0, b); 90 deg east (0, a, 0)
    np.testing.assert_allclose(ecef_from_geodetic(0.0, 0.0, 0.0), (WGS84_A, 0.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(ecef_from_geodetic(math.pi / 2, 0.0, 0.0), (0.0, 0.0, B), atol=1e-8)
    np.testing.assert_allclose(ecef_from_geodetic(0.0, math.pi / 2, 100.0), (0.0, WGS84_A + 100.0, 0.0), atol=1e-8)
    # the WGS-84 defining constants give b = 6356752.314245 m
    assert B == pytest.approx(6356752.314245, abs=1e-6)


@pytest.mark.parametrize('lat,lon', SITES)
def test_ned_axes_are_the_derivatives_of_position(lat, lon):
    # north = d p / d lat, east = d p / d lon (normalised), down = -normal: finite differences
    la, lo = math.radians(lat), math.radians(lon)
    h = 1e-7
    north = np.array(ecef_from_geodetic(la + h, lo, 0.0)) - np.array(ecef_from_geodetic(la - h, lo, 0.0))
    east = np.array(ecef_from_geodetic(la, lo + h, 0.0)) - np.array(ecef_from_geodetic(la, lo - h, 0.0))
    down = -np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    R = np.array(R_ecef_ned(la, lo))
    np.testing.assert_allclose(R[:, 0], north / np.linalg.norm(north), atol=1e-7)
    if abs(lat) < 89.0:                              # east is undefined at a pole
        np.testing.assert_allclose(R[:, 1], east / np.linalg.norm(east), atol=1e-7)
    np.testing.assert_allclose(R[:, 2], down, atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_eci_after_six_sidereal_hours_is_a_quarter_turn():
    tree = tree_from_config({'frames': [{'name': 'frd', 'parent': 'ned', 'dynamic': True}],
                             'earth': {'latitude_deg': 0.0, 'longitude_deg': 0.0}})
    sidereal_day = 2 * math.pi / K.EARTH_RATE                  # 86164.09 s
    for frac, angle in ((0.25, 90.0), (0.5, 180.0), (1.0 / 12, 30.0)):
        m = tree.lookup('eci', 'ecef', int(round(frac * sidereal_day * 1e9)))
        r = Rotation.from_quat([m.q[1], m.q[2], m.q[3], m.q[0]])
        want = Rotation.from_euler('z', angle, degrees=True)   # ecef turned +angle about z in eci
        assert (r.inv() * want).magnitude() < 1e-9, frac
        # the prime meridian's equator point is then at (cos, sin, 0) * a in eci
        p = tree.transform_point('eci', 'ecef', (WGS84_A, 0.0, 0.0), int(round(frac * sidereal_day * 1e9)))
        a = math.radians(angle)
        np.testing.assert_allclose(p, (WGS84_A * math.cos(a), WGS84_A * math.sin(a), 0.0), atol=1e-3)


def test_earth_rate_compensation_on_a_moving_tilted_body():
    # A body turning at a constant w_frd_ned from a non-identity attitude at latitude 40 deg.
    # The gyro measures w_frd_i = w_frd_ned + R_frd_ned Omega (cos L, 0, -sin L), built here
    # with scipy from the exact attitude (not with the function the compensation uses).
    lat = math.radians(40.0)
    omega_ned = K.EARTH_RATE * np.array([math.cos(lat), 0.0, -math.sin(lat)])
    q0 = Rotation.from_euler('ZYX', [70, -25, 40], degrees=True)           # frd in ned
    w_body = np.array([0.02, -0.01, 0.03])
    hz, n = 100.0, 60 * 100
    t = np.arange(n + 1) / hz
    cfg = IntegratorConfig(integrator='exp', earth_rate=True, latitude_deg=40.0, initial_quaternion=wxyz(q0))
    it = AttitudeIntegrator(cfg)
    for k in range(n + 1):
        R_ned_frd = q0 * Rotation.from_rotvec(w_body * t[k])
        meas = w_body + R_ned_frd.inv().apply(omega_ned)
        it.update(1_000_000_000 + int(round(t[k] * 1e9)), tuple(meas))
    want = q0 * Rotation.from_rotvec(w_body * t[-1])
    got = Rotation.from_quat([it.q[1], it.q[2], it.q[3], it.q[0]])
    # exp holds each (slowly turning) compensated rate over a step: 1.6e-6 rad after 60 s,
    # where a wrong sign or axis of the Earth rate costs about 2 Omega 60 s = 9e-3 rad
    assert (got.inv() * want).magnitude() < 1e-5
    # without the compensation the same samples drift by about Omega * 60 s
    it2 = AttitudeIntegrator(IntegratorConfig(integrator='exp', initial_quaternion=wxyz(q0)))
    for k in range(n + 1):
        R_ned_frd = q0 * Rotation.from_rotvec(w_body * t[k])
        it2.update(1_000_000_000 + int(round(t[k] * 1e9)), tuple(w_body + R_ned_frd.inv().apply(omega_ned)))
    got2 = Rotation.from_quat([it2.q[1], it2.q[2], it2.q[3], it2.q[0]])
    assert (got2.inv() * want).magnitude() > 0.5 * K.EARTH_RATE * 60


# --- kinematics ---------------------------------------------------------------------------------

def _motion(t):
    """R_a_b(t) for a frame b tumbling in a (scipy)."""
    return Rotation.from_euler('ZYX', [0.7 * t + 0.3, 0.4 * math.sin(1.3 * t), -0.9 * t], degrees=False)


def _w_b_a_in_a(t, h=1e-6):
    """w_b_a in a coordinates from central differences: skew(w) = dR R^T."""
    dR = (_motion(t + h).as_matrix() - _motion(t - h).as_matrix()) / (2 * h)
    S = dR @ _motion(t).as_matrix().T
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


@pytest.mark.parametrize('t', [0.0, 0.8, 2.5])
def test_dcm_derivative_against_finite_differences(t):
    # R_frd_ned = R_a_b(t)^T with frd = b, ned = a; w_frd_ned in frd
    h = 1e-6
    R = _motion(t).as_matrix().T
    w_frd = _motion(t).as_matrix().T @ _w_b_a_in_a(t)
    dR_fd = (_motion(t + h).as_matrix().T - _motion(t - h).as_matrix().T) / (2 * h)
    np.testing.assert_allclose(K.dcm_derivative(R, w_frd), dR_fd, atol=1e-8)


@pytest.mark.parametrize('t', [0.1, 1.7])
def test_transport_derivative_against_finite_differences(t):
    # u has body coordinates u_b(t) in frame b; D_b(u) (in a coordinates) is R_a_b du_b/dt,
    # D_a(u) is d/dt (R_a_b u_b): the theorem says D_a = D_b + w_b_a x u
    h = 1e-6

    def u_b(s):
        return np.array([math.sin(s), 0.5 * s * s, math.cos(2 * s)])

    def u_a(s):
        return _motion(s).apply(u_b(s))
    D_a = (u_a(t + h) - u_a(t - h)) / (2 * h)
    D_b = _motion(t).apply((u_b(t + h) - u_b(t - h)) / (2 * h))
    got = K.transport_derivative(tuple(D_b), tuple(_w_b_a_in_a(t)), tuple(u_a(t)))
    np.testing.assert_allclose(got, D_a, atol=1e-7)


def test_angular_velocities_add_and_reverse_like_composed_rotations():
    # R_c_a(t) = R_c_b(t) R_b_a(t): the angular velocity of a in c is that of a in b plus b in c
    # (all in c coordinates); b in a is minus a in b. Finite differences of scipy rotations.
    h, t = 1e-6, 0.9

    def R_b_a(s):
        return Rotation.from_rotvec([0.3 * s, -0.2 * s * s, 0.1])

    def R_c_b(s):
        return Rotation.from_euler('xyz', [0.5 * s, 0.2, -0.7 * s])

    def w(Rf, s):                        # angular velocity of the child frame in its parent's axes
        dR = (Rf(s + h).as_matrix() - Rf(s - h).as_matrix()) / (2 * h)
        S = dR @ Rf(s).as_matrix().T
        return np.array([S[2, 1], S[0, 2], S[1, 0]])
    w_a_b = R_c_b(t).apply(w(R_b_a, t))          # a relative to b, in c coordinates
    w_b_c = w(R_c_b, t)
    w_a_c = w(lambda s: R_c_b(s) * R_b_a(s), t)
    np.testing.assert_allclose(K.add_angular_velocities(tuple(w_a_b), tuple(w_b_c)), w_a_c, atol=1e-8)
    # reversing: the parent turns in the child's axes at -w (the same vector, opposite sign)
    w_b_a_in_b = -R_b_a(t).inv().apply(w(R_b_a, t))
    got = np.array(K.reverse_angular_velocity(tuple(w(R_b_a, t))))
    np.testing.assert_allclose(R_b_a(t).inv().apply(got), w_b_a_in_b, atol=1e-12)
    np.testing.assert_allclose(K.reverse_angular_velocity(np.array([[1.0, 2.0, 3.0]])), [[-1.0, -2.0, -3.0]])


# --- homogeneous transforms -----------------------------------------------------------------------

def _random_T(n=None):
    r = Rotation.random(n, random_state=RNG)
    p = RNG.normal(size=(3,) if n is None else (n, 3)) * 5
    return T.transform_from(r.as_matrix(), p)


def test_invert_transform_equals_the_general_inverse():
    Ts = _random_T(50)
    np.testing.assert_allclose(T.invert_transform(Ts), np.linalg.inv(Ts), atol=1e-12)
    np.testing.assert_allclose(T.invert_transform(Ts) @ Ts, np.broadcast_to(np.eye(4), Ts.shape), atol=1e-12)


def test_compose_transforms_equals_the_matrix_product():
    a, b, c = _random_T(20), _random_T(20), _random_T(20)
    np.testing.assert_allclose(T.compose_transforms(a, b, c), a @ b @ c, atol=1e-12)
    p = RNG.normal(size=(20, 3))
    ph = np.concatenate([p, np.ones((20, 1))], axis=1)
    np.testing.assert_allclose(T.transform_point(T.compose_transforms(a, b), p), (a @ b @ ph[..., None])[:, :3, 0],
                               atol=1e-11)


def test_solve_transform_equation_for_every_position_of_the_unknown():
    # U_T_A A_T_D = U_T_B B_T_C C_T_D, each unknown in turn, checked by putting it back
    U_A, B_C, C_D, U_B = _random_T(), _random_T(), _random_T(), _random_T()
    A_D = np.linalg.inv(U_A) @ U_B @ B_C @ C_D                         # makes the equation hold
    eq = [[U_A, A_D], [U_B, B_C, C_D]]
    for side in (0, 1):
        for i in range(len(eq[side])):
            lhs, rhs = [list(x) for x in eq]
            truth = (lhs if side == 0 else rhs)[i]
            (lhs if side == 0 else rhs)[i] = None
            np.testing.assert_allclose(T.solve_transform_equation(lhs, rhs), truth, atol=1e-10)


# --- ROS frames ------------------------------------------------------------------------------------

# The axes by name, in NED coordinates: east, north, up; and in FRD: front, left, up.
E_N_U_IN_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
F_L_U_IN_FRD = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def test_rosframes_against_axis_matrices():
    R_ned_enu = E_N_U_IN_NED.T                 # columns: the enu axes in ned
    R_frd_flu = F_L_U_IN_FRD.T
    v = RNG.normal(size=(10, 3))
    np.testing.assert_allclose(RF.enu_from_ned(v), v @ R_ned_enu, atol=1e-15)       # v_enu = R_enu_ned v_ned
    np.testing.assert_allclose(RF.flu_from_frd(v), v @ R_frd_flu, atol=1e-15)
    for r in Rotation.random(20, random_state=RNG):
        R_ned_frd = r.as_matrix()
        R_enu_flu = R_ned_enu.T @ R_ned_frd @ R_frd_flu
        q = RF.q_flu_enu_from_q_frd_ned(wxyz(r))
        got = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        np.testing.assert_allclose(got, R_enu_flu, atol=1e-12)
        # the 3-2-1 angles of the ENU/FLU attitude, from scipy on that matrix
        y_n, p_n, r_n = r.as_euler('ZYX')
        y_e, p_e, r_e = Rotation.from_matrix(R_enu_flu).as_euler('ZYX')
        got_e = RF.euler_enu_from_ned(r_n, p_n, y_n)
        assert got_e[0] == pytest.approx(r_e, abs=1e-9) and got_e[1] == pytest.approx(p_e, abs=1e-9)
        assert math.remainder(got_e[2] - y_e, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert RF.q_frd_ned_from_q_flu_enu is RF.q_flu_enu_from_q_frd_ned        # self-inverse: one formula
