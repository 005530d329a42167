# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled kernels (frames_kin/core/*.c) against their Python/numpy twins.

The integrator's hot path must be bit-identical to the Python one on every stream, good or
bad; the batch conversions equal the numpy path to rounding and raise the same errors.
"""
import math
import os
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core._native import kernels
from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig, METHODS, PurePythonIntegrator
from frames_kin.core.errors import InvalidInputError
from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.motions import coning
from support.env import REPO

T0 = 1_700_000_000_000_000_000


def messy_stream(seed, n=3000, hz=200.0):
    """Coning samples with every bad-sample class and input type mixed in."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / hz
    _, w = coning(t)
    stamps = [T0 + round(x * 1e9) for x in t]
    rates = w.tolist()
    extra = [{} for _ in range(n)]
    for k in rng.choice(np.arange(10, n), 150, replace=False):
        kind = rng.integers(12)
        if kind == 0:
            rates[k] = [math.nan, 0.0, 0.0]
        elif kind == 1:
            rates[k] = [0.0, -math.inf, 0.0]
        elif kind == 2:
            rates[k] = [0.0, 0.0, 99.0]                      # saturated
        elif kind == 3:
            stamps[k] = stamps[k - 1]                        # duplicate
        elif kind == 4:
            stamps[k] = stamps[k - 1] - 1_000_000            # a little backwards
        elif kind == 5:
            extra[k] = {'rates_valid': False}                 # covariance[0] == -1
        elif kind == 6:
            rates[k] = tuple(rates[k])
        elif kind == 7:
            rates[k] = np.array(rates[k])                    # not a list: the Python path
        elif kind == 8:
            rates[k] = [1, 0, 0]                             # ints
        elif kind == 9:
            rates[k] = [np.float64(x) for x in rates[k]]
        elif kind == 10:
            stamps[k] = np.int64(stamps[k])
        else:
            stamps[k] = 0                                    # zero stamp
    # a gap and a bag loop
    for k in range(n // 2, n):
        stamps[k] += 2_000_000_000
    for k in range(3 * n // 4, n):
        stamps[k] -= 20_000_000_000
    return stamps, rates, extra


def run(cls, config, stream, positional_valid=False):
    it = cls(config)
    out = []
    for s, r, kw in zip(*stream):
        if positional_valid and kw:
            st = it.update(s, r, None, kw['rates_valid'])
        else:
            st = it.update(s, r, **kw)
        out.append((st, it.q, it.stamp_ns, it.last_dt, tuple(it._hist[-1]) if it._hist else None))
    return out, dict(it.counts), it.bias


@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('seed', [1, 2, 3])
def test_hot_path_is_bit_identical_to_python(need_kernels, method, seed):
    cfg = IntegratorConfig(integrator=method, gyro_bias=(0.001, -0.002, 0.0005))
    stream = messy_stream(seed)
    c_out, c_counts, _ = run(AttitudeIntegrator, cfg, stream, positional_valid=seed == 2)
    p_out, p_counts, _ = run(PurePythonIntegrator, cfg, stream, positional_valid=seed == 2)
    assert c_counts == p_counts
    assert c_counts['accepted'] > 2000 and c_counts['time_jump_reset'] >= 1 and c_counts['gap_restart'] >= 1
    assert min(c_counts[k] for k in ('non_finite', 'saturated', 'duplicate_stamp', 'backwards_stamp',
                                     'no_rates', 'zero_stamp')) >= 1
    for k, (a, b) in enumerate(zip(c_out, p_out)):
        assert a == b, f'sample {k}: compiled {a} != python {b}'


def test_bias_estimation_start_is_identical(need_kernels):
    t = np.arange(1200) / 100.0
    _, w = coning(t)
    w[:300] = 0.01 * np.array([1.0, -2.0, 0.5])      # rest period with a bias
    cfg = IntegratorConfig(integrator='magnus4', bias_estimation_duration=2.5)
    stream = ([T0 + round(x * 1e9) for x in t], w.tolist(), [{}] * len(t))
    c_out, _, c_bias = run(AttitudeIntegrator, cfg, stream)
    p_out, _, p_bias = run(PurePythonIntegrator, cfg, stream)
    assert c_out == p_out and c_bias == p_bias
    assert c_bias == pytest.approx((0.01, -0.02, 0.005), abs=1e-15)


def test_hot_path_is_the_compiled_one(need_kernels):
    assert issubclass(AttitudeIntegrator, kernels.IntegratorBase)
    assert not issubclass(PurePythonIntegrator, kernels.IntegratorBase)


def test_state_attributes_round_trip_and_refuse_bad_values(need_kernels):
    it = AttitudeIntegrator(IntegratorConfig(integrator='exp'))
    it.q = [0.5, 0.5, 0.5, 0.5]
    assert it.q == (0.5, 0.5, 0.5, 0.5) and type(it.q) is tuple
    it.stamp_ns = T0
    assert it.stamp_ns == T0
    it.stamp_ns = None
    assert it.stamp_ns is None
    with pytest.raises(ValueError, match='q must have 4 numbers'):
        it.q = (1.0, 0.0, 0.0)
    with pytest.raises(TypeError):
        it.bias = (0.0, 'x', 0.0)
    assert it.q == (0.5, 0.5, 0.5, 0.5)              # unchanged by the refused set
    with pytest.raises(TypeError):
        it.update(T0)
    with pytest.raises(TypeError):
        it.update(T0, (0.0, 0.0, 0.0), bogus=1)


def test_no_reference_leak_on_the_hot_path(need_kernels):
    cfg = IntegratorConfig(integrator='magnus4')
    stamps, rates, extra = messy_stream(5, n=4000)
    it = AttitudeIntegrator(cfg)
    for s, r, kw in zip(stamps[:2000], rates, extra):
        it.update(s, r, **kw)
    probe = [0.1, 0.2, 0.3]
    before = sys.getrefcount(probe)
    tracemalloc.start()
    m0 = tracemalloc.get_traced_memory()[0]
    t = stamps[1999]
    for k in range(50000):
        t += 5_000_000
        it.update(t, probe)
    grown = tracemalloc.get_traced_memory()[0] - m0
    tracemalloc.stop()
    assert sys.getrefcount(probe) == before
    assert grown < 20_000, f'{grown} bytes kept after 50 000 samples'


# -- batch conversions ----------------------------------------------------------------------

def numpy_path(monkeypatch, fn, *args):
    with monkeypatch.context() as m:
        m.setattr(Q, 'kernels', None)
        return fn(*args)


@pytest.mark.parametrize('n', [0, 1, 2, 3, 7, 40000, 100001])
def test_batch_matrix_equals_numpy_path_and_scipy(need_kernels, monkeypatch, n):
    rots = Rotation.random(n, random_state=n) if n else None
    q = np.roll(rots.as_quat(), 1, axis=1) * 1.0004 if n else np.empty((0, 4))
    got = Q.matrix_from_quaternion(q)
    want = numpy_path(monkeypatch, Q.matrix_from_quaternion, q)
    assert got.shape == want.shape == (n, 3, 3)
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-15)
    if n:
        np.testing.assert_allclose(got, rots.as_matrix(), rtol=0, atol=1e-14)


@pytest.mark.parametrize('nq, nv', [(1, 5), (5, 1), (6, 6), (70000, 70000), (1, 70000), (70000, 1)])
def test_batch_rotate_equals_numpy_path_and_scipy(need_kernels, monkeypatch, nq, nv):
    rots = Rotation.random(nq, random_state=nq + nv)
    q = np.roll(rots.as_quat(), 1, axis=1)
    v = np.random.default_rng(nv).normal(size=(nv, 3)) * 10.0
    got = Q.rotate_vector(q, v)
    want = numpy_path(monkeypatch, Q.rotate_vector, q, v)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)
    np.testing.assert_allclose(got, rots.apply(v) if nq > 1 or nv == 1 else rots[0].apply(v),
                               rtol=0, atol=1e-13)
    # 1-D single rows broadcast the same way
    one = Q.rotate_vector(q[0], v) if nq == 1 else Q.rotate_vector(q, v[0]) if nv == 1 else None
    if one is not None:
        np.testing.assert_array_equal(one, got)


def test_threads_do_not_change_the_numbers(need_kernels):
    q = np.roll(Rotation.random(200000, random_state=4).as_quat(), 1, axis=1)
    v = np.random.default_rng(4).normal(size=(200000, 3))
    try:
        results = []
        for n in (1, 2, 3, 8):
            assert kernels.set_threads(n) == n
            results.append((Q.matrix_from_quaternion(q), Q.rotate_vector(q, v)))
        for m, r in results[1:]:
            np.testing.assert_array_equal(m, results[0][0])
            np.testing.assert_array_equal(r, results[0][1])
    finally:
        from frames_kin.core._native import threads
        kernels.set_threads(threads)


@pytest.mark.parametrize('row', [0, 5, 39999, 99999])
@pytest.mark.parametrize('bad', ['nan', 'inf', 'norm'])
def test_batch_bad_rows_raise_like_the_numpy_path(need_kernels, monkeypatch, row, bad):
    q = np.roll(Rotation.random(100000, random_state=7).as_quat(), 1, axis=1)
    v = np.ones((100000, 3))
    if bad == 'nan':
        q[row, 2] = np.nan
    elif bad == 'inf':
        q[row, 0] = np.inf
    else:
        q[row] *= 1.01
    for fn, args in ((Q.matrix_from_quaternion, (q,)), (Q.rotate_vector, (q, v))):
        with pytest.raises(InvalidInputError) as got:
            fn(*args)
        with pytest.raises(InvalidInputError) as want:
            numpy_path(monkeypatch, fn, *args)
        assert type(got.value) is type(want.value) and str(got.value) == str(want.value)
        assert str(row) in str(got.value)
    v[row, 1] = np.nan
    q[row] = (1.0, 0.0, 0.0, 0.0)
    with pytest.raises(InvalidInputError, match=f'v holds a non-finite value at index .*{row}'):
        Q.rotate_vector(q, v)


def test_other_layouts_take_the_numpy_path(need_kernels, monkeypatch):
    q = np.roll(Rotation.random(50, random_state=9).as_quat(), 1, axis=1)
    want = numpy_path(monkeypatch, Q.matrix_from_quaternion, q)
    for arr, rows in ((q.astype(np.float32), slice(None)), (np.asfortranarray(q), slice(None)),
                      (q[::2], slice(None, None, 2)), (q[3], 3)):
        np.testing.assert_allclose(Q.matrix_from_quaternion(arr), want[rows], rtol=0,
                                   atol=1e-6 if rows == slice(None) and isinstance(arr, np.ndarray)
                                   and arr.dtype == np.float32 else 1e-15)


def test_pure_python_switch():
    env = dict(os.environ, FRAMES_KIN_PURE_PYTHON='1', PYTHONPATH=f'{REPO}:{os.environ.get("PYTHONPATH", "")}')
    code = ('from frames_kin.core import _native; from frames_kin.core.attitude import integrator as I; '
            'print(_native.kernels, I.AttitudeIntegrator.__mro__[2].__name__)')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['None', '_PyIntegratorBase']
    env['FRAMES_KIN_PURE_PYTHON'] = '0'
    env['FRAMES_KIN_THREADS'] = 'two'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and 'FRAMES_KIN_THREADS must be a whole number' in out.stderr


def test_threads_variable_is_honoured(need_kernels):
    env = dict(os.environ, FRAMES_KIN_PURE_PYTHON='0', FRAMES_KIN_THREADS='3',
               PYTHONPATH=f'{REPO}:{os.environ.get("PYTHONPATH", "")}')
    out = subprocess.run([sys.executable, '-c', 'from frames_kin.core import _native; print(_native.threads)'],
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.split() == ['3'], out.stderr


def test_build_without_a_compiler_falls_back_to_python(tmp_path):
    # setup.py declares the extension optional: a failing compiler must not fail the build
    import shutil
    for name in ('setup.py', 'setup.cfg', 'package.xml'):
        shutil.copy(REPO / name, tmp_path / name)
    for name in ('frames_kin', 'resource', 'config', 'launch'):
        shutil.copytree(REPO / name, tmp_path / name, ignore=shutil.ignore_patterns('*.so', '__pycache__'))
    env = dict(os.environ, CC='false', LDSHARED='false')
    out = subprocess.run([sys.executable, 'setup.py', 'build', '--build-base', 'b'], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    lib = next((tmp_path / 'b').glob('lib*'))
    assert not list(lib.rglob('_kernels*')), 'a kernel was built with a failing compiler'
    code = ('from frames_kin.core import _native; from frames_kin.core.attitude import integrator as I; '
            'from frames_kin.core.geometry import quaternion as Q; import numpy as np; '
            'it = I.AttitudeIntegrator(); it.update(10**9, (0.0, 0.0, 2.5)); it.update(14 * 10**8, (0.0, 0.0, 2.5)); '
            'print(_native.kernels, round(it.euler321[2], 12), Q.matrix_from_quaternion(np.eye(4)).shape)')
    run = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(lib)),
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ['None', '1.0', '(4,', '3,', '3)']


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_frame_lookup_fast_path_is_bit_identical_to_python(need_kernels, seed):
    # L o D o R through one moving edge, as FrameTree plans it: every kind, inverted or not,
    # with random rotations, offsets and rates; the sample's parts as tuples or lists
    from frames_kin.core.frames.frame_tree import _frame_apply, _matrix
    rng = np.random.default_rng(seed)

    def unit():
        return tuple(float(x) for x in Rotation.random(random_state=rng).as_quat(scalar_first=True))

    for _ in range(200):
        L, R = unit(), unit()
        lp, rp = tuple(rng.normal(size=3) * 10), tuple(rng.normal(size=3) * 10)
        consts = tuple(float(x) for x in L + R + lp + rp + sum(_matrix(L), ()) + sum(_matrix(R), ()))
        sample = (123, unit(), tuple(rng.normal(size=3)), tuple(rng.normal(size=3)), tuple(rng.normal(size=3)))
        vec, pt = tuple(rng.normal(size=3) * 100), tuple(rng.normal(size=3) * 100)
        for inv in (False, True):
            for kind in (0, 1, 2, 3):
                want = _frame_apply(consts, sample, inv, kind, vec, pt)
                got = kernels.frame_apply(consts, sample, inv, kind, vec, pt)
                assert got == want, (kind, inv, got, want)
        as_lists = (sample[0],) + tuple(list(x) for x in sample[1:])
        assert kernels.frame_apply(consts, as_lists, True, 2, list(vec), list(pt)) == \
            _frame_apply(consts, sample, True, 2, vec, pt)
    with pytest.raises(ValueError):
        kernels.frame_apply(consts[:-1], sample, False, 0, vec, pt)
    with pytest.raises(ValueError):
        kernels.frame_apply(consts, (1, (1.0, 0.0, 0.0), (0.0,) * 3, (0.0,) * 3, (0.0,) * 3), False, 0, vec, pt)
    with pytest.raises(TypeError):
        kernels.frame_apply(consts, sample, False, 0, ('x', 0.0, 0.0), pt)


def test_frame_tree_uses_the_compiled_lookup(need_kernels):
    from frames_kin.core.frames import frame_tree
    assert frame_tree._APPLY is kernels.frame_apply


def test_single_rotation_is_bit_identical_to_python_and_scipy(need_kernels):
    # the compiled rotate_tuple behind rotate_vector's scalar path: the Python formula's bits
    # (random, NaN and inf values pass through unchecked), scipy's numbers, and its refusals
    rng = np.random.default_rng(5)
    for _ in range(2000):
        q = rng.normal(size=4)
        q = tuple((q / np.linalg.norm(q)).tolist())
        v = tuple(rng.normal(scale=10.0, size=3).tolist())
        assert kernels.rotate_tuple(q, v) == Q.rotate_tuple(q, v)
        assert kernels.rotate_tuple(list(q), list(v)) == Q.rotate_vector(q, v)
        ref = Rotation.from_quat([q[1], q[2], q[3], q[0]]).apply(v)
        assert np.allclose(Q.rotate_vector(q, v), ref, rtol=0, atol=1e-12)
    for v in ((math.nan, 2.0, 1), (0.0, math.inf, 1.0)):     # as Python: 0 * inf is NaN
        c, p = kernels.rotate_tuple((0.6, 0.0, 0.8, 0.0), v), Q.rotate_tuple((0.6, 0.0, 0.8, 0.0), v)
        assert np.array_equal(c, p, equal_nan=True) and any(math.isnan(x) for x in c), (c, p)
    for q, v in (((1.0, 0.0, 0.0), (1.0, 2.0, 3.0)), ((1.0, 0.0, 0.0, 0.0), 'abc'), (np.ones(4), (1.0, 2.0, 3.0))):
        with pytest.raises(TypeError):
            kernels.rotate_tuple(q, v)
    with pytest.raises(InvalidInputError):       # rotate_vector still checks before it
        Q.rotate_vector((2.0, 0.0, 0.0, 0.0), (1.0, 2.0, 3.0))
