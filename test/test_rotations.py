# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Rotations: the decks' worked examples, scipy as an oracle, property round trips, errors."""
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.errors import (NonFiniteError, NotRotationMatrixError, NotUnitQuaternionError,
                                    ShapeError, UnknownSequenceError)
from frames_kin.core.geometry import angle_axis as AA, dcm, euler as E, quaternion as Q, vectors as V

D = math.radians
RNG = np.random.default_rng(12345)


def wxyz(r):
    return tuple(np.roll(r.as_quat(), 1))


# --- the decks' worked examples: one row per slide ---------------------------------------------

def _T(R, p):
    from frames_kin.core.geometry.transform import transform_from
    return transform_from(R, p)


def _point(T, p):
    from frames_kin.core.geometry.transform import transform_point
    return transform_point(T, p)


_K = (0.707, 0.707, 0.0)
_PHI, _TH, _PSI = D(10), D(-20), D(135)


def _K_phi(f):   # seed 000 prints (2,3) as -sin: misprint, it is +sin (conventions doc)
    return np.array([[1, 0, 0], [0, math.cos(f), math.sin(f)], [0, -math.sin(f), math.cos(f)]])


def _K_theta(t):
    return np.array([[math.cos(t), 0, -math.sin(t)], [0, 1, 0], [math.sin(t), 0, math.cos(t)]])


def _K_psi(p):
    return np.array([[math.cos(p), math.sin(p), 0], [-math.sin(p), math.cos(p), 0], [0, 0, 1]])


def _seed000_q2dcm(q):
    r, x, y, z = q
    return np.array([[r * r + x * x - y * y - z * z, 2 * x * y + 2 * r * z, 2 * x * z - 2 * r * y],
                     [2 * x * y - 2 * r * z, r * r - x * x + y * y - z * z, 2 * y * z + 2 * r * x],
                     [2 * x * z + 2 * r * y, 2 * y * z - 2 * r * x, r * r - x * x - y * y + z * z]])


def _seed001_eps2R(e1, e2, e3, e4):
    # corrected r23, r31, r32, r33 (conventions doc)
    return np.array([[1 - 2 * e2 ** 2 - 2 * e3 ** 2, 2 * (e1 * e2 - e3 * e4), 2 * (e1 * e3 + e2 * e4)],
                     [2 * (e1 * e2 + e3 * e4), 1 - 2 * e1 ** 2 - 2 * e3 ** 2, 2 * (e2 * e3 - e1 * e4)],
                     [2 * (e1 * e3 - e2 * e4), 2 * (e2 * e3 + e1 * e4), 1 - 2 * e1 ** 2 - 2 * e2 ** 2]])


_Q = Q.normalize((0.9, 0.1, -0.3, 0.2))
DECK = [
    # (slide, what, computed by frames_kin, the deck's value, tolerance)
    ('001 Referenciais Rotacionados', 'B turned 30 deg about Z, BP = (0, 2, 0)',
     lambda: dcm.rz(D(30)) @ [0, 2, 0], [-1.000, 1.732, 0.0], 5e-4),
    ('001 Transformacao Generica', '30 deg about Z, 10 along X_A, 5 along Y_A (the sentence swaps them)',
     lambda: _point(_T(dcm.rz(D(30)), [10.0, 5.0, 0.0]), [3.0, 7.0, 0.0]), [9.098, 12.562, 0.0], 5e-4),
    ('001 Operador Rotacional', 'AP1 = (0, 2, 0) rotated 30 deg about Z',
     lambda: Q.rotate_vector(AA.quaternion_from_axis_angle((0, 0, 1), D(30)), (0.0, 2.0, 0.0)),
     [-1.000, 1.732, 0.0], 5e-4),
    ('001 Operador de Transformacao', 'AP1 = (3, 7, 0) rotated 30 deg about Z_A, moved 10 in X_A, 5 in Y_A',
     lambda: _point(_T(dcm.rz(D(30)), [10.0, 5.0, 0.0]), [3.0, 7.0, 0.0]), [9.098, 12.562, 0.0], 5e-4),
    ('001 Representacoes de Orientacao', 'R_x(30) (printed with 0.000 at (1,1): misprint)',
     lambda: dcm.rx(D(30)), [[1.0, 0, 0], [0, 0.866, -0.5], [0, 0.5, 0.866]], 5e-4),
    ('001 Representacoes de Orientacao', 'R_z(30) R_x(30) (printed wrong: conventions doc)',
     lambda: dcm.rz(D(30)) @ dcm.rx(D(30)), [[0.87, -0.43, 0.25], [0.50, 0.75, -0.43], [0.00, 0.50, 0.87]], 6e-3),
    ('001 Representacoes de Orientacao', 'R_x(30) R_z(30)',
     lambda: dcm.rx(D(30)) @ dcm.rz(D(30)), [[0.87, -0.50, 0.00], [0.43, 0.75, -0.50], [0.25, 0.43, 0.87]], 6e-3),
    ('001 Angulos Fixos X-Y-Z', 'Atan2 keeps the quadrant: angles of -135 and 45 deg come back as such',
     lambda: [math.degrees(a) for a in E.euler_from_matrix(dcm.rz(D(-135)) @ dcm.rx(D(45)), 'XYZ', extrinsic=True)],
     [45.0, 0.0, -135.0], 1e-12),
    ('001 Angulos de Euler Z-Y-X', 'Z-Y-X Euler = X-Y-Z fixed, angles reversed (scipy: extrinsic xyz)',
     lambda: E.matrix_from_euler([0.3, -0.4, 1.2], 'ZYX'),
     Rotation.from_euler('xyz', [1.2, -0.4, 0.3]).as_matrix(), 1e-15),
    ('001 Angulo-eixo Equivalentes', 'K = (0.707, 0.707, 0), theta = 30 deg (the matrix labelled R_Z is R_K)',
     lambda: AA.matrix_from_axis_angle(_K, D(30)),
     [[0.933, 0.067, 0.354], [0.067, 0.933, -0.354], [-0.354, 0.354, 0.866]], 1e-3),
    ('001 Angulo-eixo Equivalentes', 'the same about an axis through P = (1, 2, 3): translation',
     lambda: AA.transform_about_line(_K, D(30), [1.0, 2.0, 3.0])[:3, 3], [-1.13, 1.13, 0.05], 5e-3),
    ('001 Parametros de Euler', 'R_eps with r23, r31, r32, r33 corrected, against Rodrigues',
     lambda: Q.matrix_from_quaternion((_Q[0], _Q[1], _Q[2], _Q[3])), _seed001_eps2R(_Q[1], _Q[2], _Q[3], _Q[0]), 1e-15),
    ('000 Angulos de Euler - definicao', 'R_frd_ir = K_phi K_theta K_psi and its closed form',
     lambda: np.array(E.matrix_from_euler321(_PHI, _TH, _PSI)).T, _K_phi(_PHI) @ _K_theta(_TH) @ _K_psi(_PSI), 1e-15),
    ('000 Angulos de Euler - avaliacao', 'R_frd_ir at theta = 90 deg depends on psi - phi only',
     lambda: np.array(E.matrix_from_euler321(0.3, math.pi / 2, 1.1)).T,
     [[0, 0, -1], [-math.sin(0.8), math.cos(0.8), 0], [math.cos(0.8), math.sin(0.8), 0]], 1e-15),
    ('000 Quaternion -> Matriz de rotacao', 'the printed DCM is R_frd_ned, the transpose of ours',
     lambda: np.array(Q.matrix_from_quaternion(_Q)).T, _seed000_q2dcm(_Q), 1e-15),
    ('000 Matriz de rotacao -> Angulos de Euler', 'the angles that built R_frd_ned = K_phi K_theta K_psi come back',
     lambda: E.euler321_from_matrix(tuple(map(tuple, (_K_phi(_PHI) @ _K_theta(_TH) @ _K_psi(_PSI)).T))),
     [_PHI, _TH, _PSI], 1e-14),
    ('000 Angulos de Euler -> Quaternion', 'the closed form, as a rotation',
     lambda: np.array(Q.matrix_from_quaternion(E.quaternion_from_euler321(_PHI, _TH, _PSI))).T,
     _K_phi(_PHI) @ _K_theta(_TH) @ _K_psi(_PSI), 1e-15),
    ('000 Matriz de rotacao (DCM)', 'skew matrix, third row [-wy, wx, 0] (printed [wy, wx, 0]: misprint)',
     lambda: V.skew((0.3, -0.7, 1.1)), [[0, -1.1, -0.7], [1.1, 0, -0.3], [0.7, 0.3, 0]], 0.0),
    ('000 Rotacao de matriz antissimetrica', '~w_a = R_a_b ~w_b R_b_a',
     lambda: dcm.rotate_skew(dcm.rz(0.4), V.skew([0.1, 0.2, -0.3])), V.skew(dcm.rz(0.4) @ [0.1, 0.2, -0.3]), 1e-15),
    ('001 Consideracoes Computacionais', 'product of two rotations with 24 multiplications',
     lambda: dcm.compose_24(dcm.rz(0.4), dcm.rx(-1.1)), dcm.rz(0.4) @ dcm.rx(-1.1), 1e-15),
]


@pytest.mark.parametrize('slide,what,got,want,tol', DECK, ids=[f'{r[0]}: {r[1]}' for r in DECK])
def test_deck_worked_examples(slide, what, got, want, tol):
    np.testing.assert_allclose(np.asarray(got(), dtype=float), np.asarray(want, dtype=float), atol=tol, rtol=0)


def test_seed001_xyz_fixed_gimbal_lock_rules():
    # seed 001 X-Y-Z fixed at beta = +90: alpha = 0, gamma = atan2(r12, r22); -90: -atan2(r12, r22)
    for beta in (90.0, -90.0):
        R = E.matrix_from_euler([D(25), D(beta), D(40)], 'XYZ', extrinsic=True)
        g, b, a = E.euler_from_matrix(R, 'XYZ', extrinsic=True)
        assert a == 0.0 and b == pytest.approx(D(beta), abs=1e-12)
        sign = 1.0 if beta > 0 else -1.0
        assert g == pytest.approx(sign * math.atan2(R[0, 1], R[1, 1]), abs=1e-12)
        np.testing.assert_allclose(E.matrix_from_euler([g, b, a], 'XYZ', extrinsic=True), R, atol=1e-14)


def test_seed001_zyz_degenerate_rules():
    # seed 001 Z-Y-Z: beta = 0 -> alpha = 0, gamma = atan2(-r12, r11); beta = 180 -> atan2(r12, -r11)
    R = E.matrix_from_euler([D(30), 0.0, D(20)], 'ZYZ')
    a, b, g = E.euler_from_matrix(R, 'ZYZ')
    assert (a, b) == (0.0, 0.0) and g == pytest.approx(math.atan2(-R[0, 1], R[0, 0]), abs=1e-12)
    R = E.matrix_from_euler([D(30), math.pi, D(20)], 'ZYZ')
    a, b, g = E.euler_from_matrix(R, 'ZYZ')
    assert a == 0.0 and b == pytest.approx(math.pi, abs=1e-12)
    assert g == pytest.approx(math.atan2(R[0, 1], -R[0, 0]), abs=1e-12)


def test_seed001_compose_24_and_chain():
    A, B, C = (Rotation.random(random_state=i).as_matrix() for i in range(3))
    np.testing.assert_allclose(dcm.compose_24(A, B), A @ B, atol=1e-15)
    v = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(dcm.apply_chain([A, B, C], v), A @ B @ C @ v, atol=1e-14)


# --- scipy as the oracle ----------------------------------------------------------------------

@pytest.mark.parametrize('seq', E.SEQUENCES)
@pytest.mark.parametrize('extrinsic', [False, True])
def test_euler_against_scipy(seq, extrinsic):
    rots = Rotation.random(300, random_state=2 * E.SEQUENCES.index(seq) + extrinsic)     # fixed seeds
    name = seq.lower() if extrinsic else seq
    ref = rots.as_euler(name)
    got = E.euler_from_matrix(rots.as_matrix(), seq, extrinsic=extrinsic)
    np.testing.assert_allclose(got, ref, atol=1e-10)
    np.testing.assert_allclose(E.matrix_from_euler(ref, seq, extrinsic=extrinsic), rots.as_matrix(), atol=1e-14)
    for k in range(5):
        np.testing.assert_allclose(E.euler_from_quaternion(wxyz(rots[k]), seq, extrinsic=extrinsic),
                                   ref[k], atol=1e-10)


def test_quaternion_against_scipy():
    rots = Rotation.random(500, random_state=7)
    qs = np.roll(rots.as_quat(), 1, axis=1)
    np.testing.assert_allclose(Q.matrix_from_quaternion(qs), rots.as_matrix(), atol=1e-15)
    back = Q.quaternion_from_matrix(rots.as_matrix())
    np.testing.assert_allclose(np.abs(np.sum(back * qs, axis=1)), 1.0, atol=1e-14)
    v = RNG.normal(size=(500, 3))
    np.testing.assert_allclose(Q.rotate_vector(qs, v), rots.apply(v), atol=1e-14)
    np.testing.assert_allclose(Q.rotation_vector_from_quaternion(qs), rots.as_rotvec(), atol=1e-12)
    qr = Q.quaternion_from_rotation_vector(rots.as_rotvec())
    np.testing.assert_allclose(np.abs(np.sum(qr * qs, axis=1)), 1.0, atol=1e-14)
    comp = Q.multiply(qs[:250], qs[250:])
    np.testing.assert_allclose(Q.matrix_from_quaternion(comp), (rots[:250] * rots[250:]).as_matrix(), atol=1e-14)
    for k in range(20):
        assert Q.rotate_vector(tuple(qs[k]), tuple(v[k])) == pytest.approx(tuple(rots[k].apply(v[k])), abs=1e-14)
        d = Q.angle_between(tuple(qs[k]), tuple(qs[k + 1]))
        assert d == pytest.approx((rots[k].inv() * rots[k + 1]).magnitude(), abs=1e-12)


def test_slerp_against_scipy():
    from scipy.spatial.transform import Slerp
    r = Rotation.random(2, random_state=3)
    s = Slerp([0, 1], r)
    ts = np.linspace(0, 1, 11)
    got = Q.slerp(wxyz(r[0]), wxyz(r[1]), ts)
    ref = np.roll(s(ts).as_quat(), 1, axis=1)
    np.testing.assert_allclose(np.abs(np.sum(got * ref, axis=1)), 1.0, atol=1e-13)


def test_matrix_quaternion_180_degrees_exact():
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -2, 3]):
        k = np.array(axis, float) / np.linalg.norm(axis)
        R = AA.matrix_from_axis_angle(tuple(k), math.pi)
        q = Q.quaternion_from_matrix(R)
        np.testing.assert_allclose(Q.matrix_from_quaternion(q), R, atol=1e-15)
        K, th = AA.axis_angle_from_matrix(R)
        assert th == pytest.approx(math.pi, abs=1e-15)
        assert abs(np.dot(K, k)) == pytest.approx(1.0, abs=1e-15)


def test_axis_angle_small_and_alternate():
    k = (0.0, 0.6, 0.8)
    for th in (1e-12, 1e-7, 1e-3):
        K, t = AA.axis_angle_from_matrix(AA.matrix_from_axis_angle(k, th))
        assert t == pytest.approx(th, rel=1e-6)
        if th > 1e-9:
            np.testing.assert_allclose(K, k, atol=1e-4)
    K2, t2 = AA.alternate_axis_angle(k, 0.4)
    np.testing.assert_allclose(AA.matrix_from_axis_angle(K2, t2), AA.matrix_from_axis_angle(k, 0.4), atol=1e-15)


def test_exp_log_general_quaternion():
    q = (0.3, -0.2, 0.5, 0.1)
    back = Q.quaternion_exp(Q.quaternion_log(q))
    np.testing.assert_allclose(back, q, atol=1e-15)


def test_cayley_both_ways():
    s = np.array([0.2, -0.5, 0.3])
    R = dcm.matrix_from_cayley(s)
    assert dcm.is_rotation_matrix(R)
    np.testing.assert_allclose(dcm.cayley_from_matrix(R), s, atol=1e-14)


def test_orthonormalize_and_tensors():
    R = Rotation.random(random_state=1).as_matrix()
    drift = R + 1e-4 * RNG.normal(size=(3, 3))
    for method in ('gram_schmidt', 'svd'):
        Rn = dcm.orthonormalize(drift, method=method)
        assert dcm.orthonormality_error(Rn) < 1e-14 and abs(np.linalg.det(Rn) - 1) < 1e-14
        assert np.abs(Rn - R).max() < 1e-3
    svd = dcm.nearest_rotation(drift)
    gs = dcm.orthonormalize(drift)
    assert np.linalg.norm(svd - drift) <= np.linalg.norm(gs - drift) + 1e-15
    w = np.array([0.1, 0.2, -0.3])
    np.testing.assert_allclose(dcm.rotate_skew(R, V.skew(w)), V.skew(R @ w), atol=1e-15)
    J = np.diag([1.0, 2.0, 3.0])
    np.testing.assert_allclose(np.linalg.eigvalsh(dcm.rotate_tensor(R, J)), [1, 2, 3], atol=1e-14)


def test_vectors():
    u, v = (1.0, 2.0, 3.0), (-2.0, 0.5, 1.0)
    assert V.angle_between_vectors(u, v) == pytest.approx(
        math.acos(np.dot(u, v) / np.linalg.norm(u) / np.linalg.norm(v)))
    assert V.angle_between_vectors((1.0, 0, 0), (1.0, 1e-9, 0)) == pytest.approx(1e-9, rel=1e-9)
    np.testing.assert_allclose(np.add(V.project(u, v), V.reject(u, v)), u)
    assert np.dot(V.reject(u, v), v) == pytest.approx(0.0, abs=1e-14)
    w = (0.3, -1.0, 2.0)
    np.testing.assert_allclose(V.triple_product(u, v, w), np.cross(u, np.cross(v, w)), atol=1e-14)
    np.testing.assert_allclose(V.unskew(V.skew(w)), w)
    arr = RNG.normal(size=(10, 3))
    np.testing.assert_allclose(V.norm(arr), np.linalg.norm(arr, axis=1))


# --- properties ---------------------------------------------------------------------------------

angle = st.floats(-math.pi, math.pi)
near_lock = st.floats(-1e-6, 1e-6)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(E.SEQUENCES), st.booleans(), angle, st.floats(0, math.pi), angle,
       st.sampled_from([None, 0.0, 'lock']), near_lock)
def test_euler_round_trip_property(seq, ext, a, b, c, special, eps):
    proper = seq[0] == seq[2]
    mid = b if proper else b - math.pi / 2
    if special == 'lock':            # at and near gimbal lock
        mid = (0.0 if proper else math.pi / 2) + eps
    R = E.matrix_from_euler([a, mid, c], seq, extrinsic=ext)
    back = E.euler_from_matrix(R, seq, extrinsic=ext)
    np.testing.assert_allclose(E.matrix_from_euler(back, seq, extrinsic=ext), R, atol=2e-13)
    lo, hi = (0.0, math.pi) if proper else (-math.pi / 2, math.pi / 2)
    assert lo - 1e-12 <= back[1] <= hi + 1e-12
    assert all(-math.pi < x <= math.pi for x in (back[0], back[2]))


@settings(max_examples=300, deadline=None)
@given(angle, st.floats(-math.pi / 2, math.pi / 2), angle, near_lock, st.booleans())
def test_euler321_fast_paths_property(roll, pitch, yaw, eps, lock):
    if lock:
        pitch = math.copysign(math.pi / 2, pitch) - math.copysign(abs(eps), pitch)
    M = E.matrix_from_euler321(roll, pitch, yaw)
    for got in (E.euler321_from_matrix(M), E.euler321_from_quaternion(E.quaternion_from_euler321(roll, pitch, yaw))):
        np.testing.assert_allclose(E.matrix_from_euler321(*got), M, atol=2e-13)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12).filter(
    lambda x: all(np.linalg.norm(x[i:i + 4]) > 0.1 for i in (0, 4, 8))))
def test_quaternion_properties(x):
    a, b, c = (Q.normalize(tuple(x[i:i + 4])) for i in (0, 4, 8))
    np.testing.assert_allclose(Q.multiply(Q.multiply(a, b), c), Q.multiply(a, Q.multiply(b, c)), atol=1e-15)
    # q and -q: the same rotation, distance 0
    neg = tuple(-v for v in a)
    np.testing.assert_allclose(Q.matrix_from_quaternion(neg), Q.matrix_from_quaternion(a), atol=1e-15)
    assert Q.angle_between(a, neg) == pytest.approx(0.0, abs=1e-7)
    R = np.array(Q.matrix_from_quaternion(Q.multiply(a, b)))
    assert dcm.orthonormality_error(R) < 1e-14 and np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    qq = Q.quaternion_from_matrix(tuple(map(tuple, R)))
    assert Q.angle_between(qq, Q.multiply(a, b)) < 1e-7
    np.testing.assert_allclose(Q.multiply(a, Q.inverse(a)), (1, 0, 0, 0), atol=1e-15)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=6, max_size=6))
def test_point_vs_vector_rules(x):
    from frames_kin.core.geometry.transform import transform_from, transform_point, transform_vector
    T = transform_from(Rotation.from_rotvec(np.array(x[:3]) / 10).as_matrix(), x[3:])
    p1, p2 = np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 2.0])
    # a free vector is the difference of two points: translation cancels
    np.testing.assert_allclose(transform_vector(T, p1 - p2),
                               transform_point(T, p1) - transform_point(T, p2), atol=1e-12)


# --- errors -----------------------------------------------------------------------------------

def test_errors_say_what_and_where():
    with pytest.raises(NotUnitQuaternionError, match='rotate_vector: q has norm 2'):
        Q.rotate_vector((2.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(NonFiniteError, match='non-finite'):
        Q.matrix_from_quaternion((math.nan, 0.0, 0.0, 1.0))
    with pytest.raises(ShapeError, match=r'must have shape \(4,\)'):
        Q.matrix_from_quaternion(np.zeros((3, 3)))
    with pytest.raises(NotUnitQuaternionError, match='at row 1'):
        Q.matrix_from_quaternion(np.array([[1.0, 0, 0, 0], [0.5, 0, 0, 0]]))
    with pytest.raises(NotRotationMatrixError, match='euler_from_matrix: R is not a rotation'):
        E.euler_from_matrix(np.eye(3) * 2, 'ZYX')
    with pytest.raises(NotRotationMatrixError):
        E.euler_from_matrix(np.diag([1.0, 1.0, -1.0]), 'ZYX')     # a reflection
    with pytest.raises(UnknownSequenceError, match='consecutive axes'):
        E.matrix_from_euler([0, 0, 0], 'ZZY')
    with pytest.raises(UnknownSequenceError):
        E.matrix_from_euler([0, 0, 0], 'ABC')
    with pytest.raises(ShapeError):
        Q.rotate_vector((1.0, 0.0, 0.0), (1.0, 0.0, 0.0))
