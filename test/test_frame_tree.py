# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Frame tree: tf2 buffer cases re-expressed, pytransform3d as an oracle, velocities against
finite differences of positions, Earth frames, the config schema."""
import math
import threading

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.errors import (ConfigError, ConnectivityError, ExtrapolationError,
                                    FrameLookupError, FrameTreeError, TransformError)
from frames_kin.core.frames.frame_tree import FrameTree
from frames_kin.core.frames.frames_config import load_frames, tree_from_config
from frames_kin.core.geometry import quaternion as Q
from support.env import REPO

S = 1_000_000_000
RNG = np.random.default_rng(2024)


def rand_q():
    return tuple(np.roll(Rotation.random(random_state=RNG).as_quat(), 1))


# --- tf2's buffer-core cases ------------------------------------------------------------------

def test_nothing_exists_and_one_exists():
    t = FrameTree()
    with pytest.raises(FrameLookupError, match="'a' does not exist"):
        t.lookup('a', 'b')
    t.add_frame('child', 'foo')
    with pytest.raises(FrameLookupError, match="'bar' does not exist"):
        t.lookup('foo', 'bar')
    with pytest.raises(FrameLookupError, match='empty'):
        t.lookup('', 'foo')
    assert isinstance(FrameLookupError('x'), TransformError)


def test_extrapolation_backward_and_forward():
    t = FrameTree()
    t.add_frame('bar', 'foo', dynamic=True)
    with pytest.raises(ExtrapolationError, match='no data yet'):
        t.lookup('foo', 'bar', 2 * S)
    t.set_dynamic('bar', 2 * S, (1.0, 0, 0, 0))
    t.lookup('foo', 'bar', 2 * S)
    with pytest.raises(ExtrapolationError, match='future'):
        t.lookup('foo', 'bar', 4 * S)
    t.set_dynamic('bar', 3 * S, (1.0, 0, 0, 0))
    with pytest.raises(ExtrapolationError, match='past'):
        t.lookup('foo', 'bar', 1 * S)
    with pytest.raises(ExtrapolationError, match='future'):
        t.lookup('foo', 'bar', 4 * S)


def test_static_lookups_hold_at_any_time():
    t = FrameTree()
    t.add_frame('bar', 'foo', p=(1.0, 2.0, 3.0))
    for stamp in (0, 1, 10 ** 18):
        assert t.transform_point('foo', 'bar', (0.0, 0.0, 0.0), stamp) == (1.0, 2.0, 3.0)


@pytest.mark.parametrize('q', [(0.0, 0.0, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.05)])
def test_denormalised_quaternions_rejected(q):
    t = FrameTree()
    with pytest.raises(FrameTreeError, match='norm'):
        t.add_frame('child', 'foo', q)
    t.add_frame('d', 'foo', dynamic=True)
    with pytest.raises(FrameTreeError, match='norm'):
        t.set_dynamic('d', S, q)


def test_quaternion_within_tf2_tolerance_is_normalised():
    t = FrameTree()
    t.add_frame('c', 'p', (1.0, 0.0, 0.0, 0.0009))
    q = t.lookup('p', 'c').q
    assert abs(Q.norm(q) - 1.0) < 1e-15


@pytest.mark.parametrize('bad', [(math.nan, 0, 0), (0, math.inf, 0)])
def test_nan_rejected(bad):
    t = FrameTree()
    with pytest.raises(FrameTreeError, match='non-finite'):
        t.add_frame('c', 'p', p=bad)
    t.add_frame('d', 'p', dynamic=True)
    with pytest.raises(FrameTreeError, match='non-finite'):
        t.set_dynamic('d', S, (1.0, 0, 0, 0), p=bad)


def test_structure_errors():
    t = FrameTree()
    t.add_frame('b', 'a')
    t.add_frame('c', 'b')
    with pytest.raises(FrameTreeError, match='cycle'):
        t.add_frame('a', 'c')                      # ring-shaped attempt
    with pytest.raises(FrameTreeError, match='already has parent'):
        t.add_frame('c', 'a')                      # a second parent
    with pytest.raises(FrameTreeError, match='already exists'):
        t.add_frame('c', 'b')                      # duplicate
    with pytest.raises(FrameTreeError, match='non-empty'):
        t.add_frame('', 'a')
    with pytest.raises(FrameTreeError, match='own parent'):
        t.add_frame('x', 'x')
    with pytest.raises(FrameTreeError, match='start with "/"'):
        t.add_frame('/x', 'a')
    t.add_frame('y', 'z')
    with pytest.raises(ConnectivityError, match="roots are 'a' and 'z'|roots are 'z' and 'a'"):
        t.lookup('c', 'y')


def chain_values():
    return [(rand_q(), tuple(RNG.normal(size=3))) for _ in range(6)]


def test_chain_v_and_y_against_composition():
    # chain a-b-c-d, V: b <- a -> e, Y: c and f under b
    vals = chain_values()
    t = FrameTree()
    t.add_frame('b', 'a', *vals[0])
    t.add_frame('c', 'b', *vals[1])
    t.add_frame('d', 'c', *vals[2])
    t.add_frame('e', 'a', *vals[3])
    t.add_frame('f', 'b', *vals[4])

    def T(q, p):
        M = np.eye(4)
        M[:3, :3] = Q.matrix_from_quaternion(q)
        M[:3, 3] = p
        return M
    Tab, Tbc, Tcd, Tae, Tbf = (T(*v) for v in vals[:5])
    cases = {('a', 'd'): Tab @ Tbc @ Tcd, ('d', 'a'): np.linalg.inv(Tab @ Tbc @ Tcd),
             ('e', 'd'): np.linalg.inv(Tae) @ Tab @ Tbc @ Tcd, ('f', 'c'): np.linalg.inv(Tbf) @ Tbc,
             ('d', 'f'): np.linalg.inv(Tbc @ Tcd) @ Tbf, ('c', 'c'): np.eye(4)}
    p = np.array([0.3, -1.0, 2.0])
    for (tgt, src), M in cases.items():
        np.testing.assert_allclose(t.transform_point(tgt, src, tuple(p)), M[:3, :3] @ p + M[:3, 3], atol=1e-12)
        np.testing.assert_allclose(t.transform_vector(tgt, src, tuple(p)), M[:3, :3] @ p, atol=1e-12)


def test_interpolation_slerp_and_linear():
    t = FrameTree()
    t.add_frame('b', 'a', dynamic=True)
    q0, q1 = rand_q(), rand_q()
    t.set_dynamic('b', 1 * S, q0, p=(0.0, 0.0, 0.0))
    t.set_dynamic('b', 3 * S, q1, p=(2.0, 4.0, 6.0))
    m = t.lookup('a', 'b', 2 * S)
    assert m.p == pytest.approx((1.0, 2.0, 3.0))
    assert Q.angle_between(m.q, Q.slerp(q0, q1, 0.5)) < 1e-12
    assert t.lookup('a', 'b').stamp_ns == 3 * S


@pytest.mark.parametrize('frac', [0.1, 0.25, 0.8])
def test_interpolation_off_the_middle_against_scipy(frac):
    # away from the midpoint, where a fraction measured from the wrong end would agree
    from scipy.spatial.transform import Slerp
    t = FrameTree()
    t.add_frame('b', 'a', dynamic=True)
    q0, q1 = rand_q(), rand_q()
    p0, p1 = np.array([1.0, -2.0, 0.5]), np.array([3.0, 4.0, -6.0])
    t.set_dynamic('b', 10 * S, q0, p=tuple(p0))
    t.set_dynamic('b', 12 * S, q1, p=tuple(p1))
    stamp = 10 * S + int(round(frac * 2 * S))
    m = t.lookup('a', 'b', stamp)
    want = Slerp([0.0, 1.0], Rotation.from_quat([np.roll(q0, -1), np.roll(q1, -1)]))([frac])[0]
    got = Rotation.from_quat(np.roll(m.q, -1))
    assert (want.inv() * got).magnitude() < 1e-12
    assert m.p == pytest.approx(tuple(p0 + frac * (p1 - p0)), abs=1e-12)


def test_history_is_bounded():
    t = FrameTree(history_s=1.0)
    t.add_frame('b', 'a', dynamic=True)
    for k in range(100):
        t.set_dynamic('b', k * S // 10, (1.0, 0, 0, 0))
    assert t.as_dict()['b']['samples'] == 11
    with pytest.raises(ExtrapolationError):
        t.lookup('a', 'b', 5 * S)


def test_latest_is_the_common_time_of_the_path():
    t = FrameTree()
    t.add_frame('b', 'a', dynamic=True)
    t.add_frame('c', 'a', dynamic=True)
    for k in range(1, 4):
        t.set_dynamic('b', k * S, (1.0, 0, 0, 0))
    t.set_dynamic('c', 1 * S, (1.0, 0, 0, 0))
    t.set_dynamic('c', 2 * S, (1.0, 0, 0, 0))
    assert t.lookup('b', 'c').stamp_ns == 2 * S


# --- pytransform3d as the oracle ------------------------------------------------------------

def test_random_trees_against_pytransform3d():
    from pytransform3d.transform_manager import TransformManager
    from pytransform3d.transformations import transform_from_pq
    for trial in range(10):
        t = FrameTree()
        tm = TransformManager()
        names = ['f0']
        for k in range(1, 12):
            parent = names[int(RNG.integers(len(names)))]
            q, p = rand_q(), tuple(RNG.normal(size=3))
            t.add_frame(f'f{k}', parent, q, p)
            tm.add_transform(f'f{k}', parent, transform_from_pq(np.r_[p, q]))   # child -> parent
            names.append(f'f{k}')
        for _ in range(20):
            a, b = (names[int(i)] for i in RNG.integers(len(names), size=2))
            ref = tm.get_transform(b, a)                                           # b -> a: T_a_b
            m = t.lookup(a, b)
            got = np.eye(4)
            got[:3, :3] = Q.matrix_from_quaternion(m.q)
            got[:3, 3] = m.p
            np.testing.assert_allclose(got, ref, atol=1e-12)


# --- velocities: the transport theorem against finite differences ---------------------------------

def moving_tree(t_ns):
    """b turns and moves in a; c turns and moves in b (constant-rate edges)."""
    tree = FrameTree()
    tree.add_frame('b', 'a', (0.9, 0.1, -0.3, 0.3), (1.0, -2.0, 0.5), w=(0.3, -0.5, 0.8), v=(0.2, 0.1, -0.4))
    tree.add_frame('c', 'b', (0.6, -0.4, 0.2, 0.6633249580710799), (0.5, 0.2, -1.0),
                   w=(-1.1, 0.4, 0.2), v=(-0.3, 0.6, 0.1))
    tree.add_frame('d', 'a', (0.8, 0.0, 0.6, 0.0), (0.0, 1.0, 0.0), w=(0.0, 0.2, -0.7), v=(0.5, 0.0, 0.0))
    return tree


def test_velocity_transform_against_finite_differences():
    tree = moving_tree(0)
    p_c0 = np.array([0.4, -0.7, 1.3])
    v_c = np.array([0.25, -0.1, 0.3])          # the point moves in c
    t0, h = 2 * S, 1e-4
    for target in ('a', 'b', 'd'):
        got = np.array(tree.transform_velocity(target, 'c', tuple(v_c), tuple(p_c0), t0))

        def pos(dt):
            stamp = t0 + int(round(dt * 1e9))
            return np.array(tree.transform_point(target, 'c', tuple(p_c0 + v_c * dt), stamp))
        fd = (pos(h) - pos(-h)) / (2 * h)
        np.testing.assert_allclose(got, fd, atol=1e-7)


def test_transport_theorem_acceleration_terms_against_finite_differences():
    # Point C moving in b, b turning (varying rate) and moving in a: sum of the five terms
    from frames_kin.core.geometry.kinematics import acceleration_terms, velocity_in_frame

    def R_ab(t):
        return Rotation.from_rotvec([0.3 * t, -0.2 * t ** 2, 0.1 * t]).as_matrix()

    def p_B(t):
        return np.array([t, 0.5 * t ** 2, -t ** 3 / 3])

    def p_Cb(t):
        return np.array([1 + 0.2 * t, -0.5 * t ** 2, 0.3])

    def p_C(t):
        return p_B(t) + R_ab(t) @ p_Cb(t)

    def omega(tt):                              # w_b_a in a: (dR/dt) R^T = ~w
        D = (R_ab(tt + h) - R_ab(tt - h)) / (2 * h) @ R_ab(tt).T
        return np.array([D[2, 1], D[0, 2], D[1, 0]])
    t, h = 0.7, 1e-4
    w = omega(t)
    alpha = (omega(t + h) - omega(t - h)) / (2 * h)
    R = R_ab(t)
    v_Cb = R @ (p_Cb(t + h) - p_Cb(t - h)) / (2 * h)
    a_Cb = R @ (p_Cb(t + h) - 2 * p_Cb(t) + p_Cb(t - h)) / h ** 2
    v_B = (p_B(t + h) - p_B(t - h)) / (2 * h)
    a_B = (p_B(t + h) - 2 * p_B(t) + p_B(t - h)) / h ** 2
    r = R @ p_Cb(t)
    v_fd = (p_C(t + h) - p_C(t - h)) / (2 * h)
    a_fd = (p_C(t + h) - 2 * p_C(t) + p_C(t - h)) / h ** 2
    np.testing.assert_allclose(velocity_in_frame(v_Cb, v_B, w, r), v_fd, atol=1e-6)
    terms = acceleration_terms(a_Cb, a_B, alpha, w, v_Cb, r)
    np.testing.assert_allclose(terms['total'], a_fd, atol=1e-4)


# --- Earth frames, config, introspection, threads ----------------------------------------------

def test_earth_frames():
    from frames_kin.core.geometry.earth import ecef_from_geodetic
    tree = tree_from_config({'frames': [{'name': 'frd', 'parent': 'ned', 'dynamic': True}],
                             'earth': {'latitude_deg': 45.0, 'longitude_deg': 10.0, 'altitude_m': 100.0}})
    # down in NED points towards the Earth's axis side: the origin of ned is on the ellipsoid
    p = np.array(tree.transform_point('ecef', 'ned', (0.0, 0.0, 0.0)))
    np.testing.assert_allclose(p, ecef_from_geodetic(math.radians(45), math.radians(10), 100.0))
    up = np.array(tree.transform_vector('ecef', 'ned', (0.0, 0.0, -1.0)))
    lat = math.radians(45.0)
    assert up[2] == pytest.approx(math.sin(lat)) and np.linalg.norm(up) == pytest.approx(1.0)
    # a point fixed on Earth moves in ECI at Omega x r
    v = np.array(tree.transform_velocity('eci', 'ecef', (0.0, 0.0, 0.0), tuple(p), 0))
    np.testing.assert_allclose(v, np.cross([0, 0, 7.2921150e-5], p), rtol=1e-12)


def test_default_frames_file_and_introspection(tmp_path):
    tree = load_frames(REPO / 'config' / 'frames.yaml')
    assert set(tree.frames()) >= {'ned', 'frd', 'flu', 'enu', 'imu_link'}
    tree.set_dynamic('frd', S, (1.0, 0, 0, 0))
    assert tree.transform_vector('enu', 'flu', (1.0, 2.0, 3.0)) == pytest.approx((-2.0, 1.0, 3.0), abs=1e-14)
    text = tree.text_tree()
    assert text.splitlines()[0] == 'ned (root)' and 'imu_link (static)' in text
    import yaml
    d = yaml.safe_load(tree.as_yaml())
    assert d['frd']['parent'] == 'ned' and d['frd']['most_recent_stamp_ns'] == S
    png = tmp_path / 'tree.png'
    tree.draw_png(png)
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 5000


@pytest.mark.parametrize('entry,pattern', [
    ({'name': 'x', 'parent': 'ned', 'rotation': {'quaternion': [2, 0, 0, 0]}}, "frames\\[1\\] 'x'.*norm"),
    ({'name': 'x', 'parent': 'ned', 'rotation': {'euler_deg': [1, 2, 3], 'sequence': 'ZZY'}}, 'consecutive'),
    ({'name': 'x', 'parent': 'ned', 'translation': [1, 2]}, 'translation must be 3'),
    ({'name': 'x', 'parent': 'ned', 'colour': 'red'}, 'unknown keys'),
    ({'name': 'frd', 'parent': 'enu'}, 'already has parent'),
])
def test_config_errors_name_the_entry(entry, pattern):
    with pytest.raises(ConfigError, match=pattern):
        tree_from_config({'frames': [{'name': 'frd', 'parent': 'ned', 'dynamic': True}, entry]})


def test_euler_rotation_in_config():
    tree = tree_from_config({'frames': [{'name': 'x', 'parent': 'a', 'rotation': {
        'euler_deg': [90, 0, 0], 'sequence': 'ZYX'}}]})
    assert tree.transform_vector('a', 'x', (1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)


def test_consistent_snapshots_under_concurrent_writes():
    # history of 2000 ns with a sample every ns: the writer trims all the time while the reader
    # looks up; every lookup that succeeds must see one whole sample (pose and stamp agree)
    tree = FrameTree(history_s=2e-6)
    tree.add_frame('b', 'a', dynamic=True)
    tree.add_frame('c', 'b', p=(1.0, 0.0, 0.0))
    stop = threading.Event()
    written = [0]

    def writer():
        k = 1
        while not stop.is_set():
            ang = 0.001 * k
            tree.set_dynamic('b', k, (math.cos(ang / 2), 0.0, 0.0, math.sin(ang / 2)), p=(float(k), 0.0, 0.0))
            written[0] = k
            k += 1
    th = threading.Thread(target=writer)
    th.start()
    checked = stamped = refused = 0
    try:
        while checked < 2000 or stamped < 200:
            try:
                m = tree.lookup('a', 'c')
                checked += 1
                k = m.stamp_ns
                ang = 0.001 * k
                np.testing.assert_allclose(m.p, (k + math.cos(ang), math.sin(ang), 0.0), atol=1e-9)
                t = max(1, written[0] - 500)        # a stamp inside the kept history, or trimmed by now
                m = tree.lookup('a', 'c', t)
                stamped += 1
                np.testing.assert_allclose(m.p, (t + math.cos(0.001 * t), math.sin(0.001 * t), 0.0), atol=1e-6)
            except ExtrapolationError:
                refused += 1
    finally:
        stop.set()
        th.join(timeout=5)
    # trimming happened (the history never grew past its window) and many lookups were checked
    assert written[0] > 20000 and len(tree._edges['b'].hist) <= 2100 + 32, (written[0], len(tree._edges['b'].hist))
    assert checked >= 2000 and stamped >= 200, (checked, stamped, refused)
