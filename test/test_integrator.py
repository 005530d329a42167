# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Integrator: analytic motions and convergence orders, bad streams, batch path, real data."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.batch import propagate
from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig, METHODS, PurePythonIntegrator
from frames_kin.core.errors import ConfigError, StationarityError
from frames_kin.core.geometry import quaternion as Q
from support.motions import coning, MOTIONS

T0 = 1_000_000_000_000


def run(method, motion, hz, seconds=60.0, cls=AttitudeIntegrator, **kw):
    n = int(seconds * hz)
    t = np.arange(n + 1) / hz
    q_true, w = MOTIONS[motion](t)
    cfg = IntegratorConfig(integrator=method, initial_attitude_source='quaternion',
                           initial_quaternion=tuple(q_true[0]), **kw)
    it = cls(cfg)
    for k in range(n + 1):
        assert it.update(T0 + round(t[k] * 1e9), tuple(w[k])) == 'accepted'
    return Q.angle_between(it.q, tuple(q_true[-1]))


# theory: global order of each method per motion (constant rate: exact for exp/magnus4)
ORDER = {
    'magnus6': {'fixed_axis': 6, 'coning': 6},
    'magnus4': {'fixed_axis': 4, 'coning': 4},
    'exp': {'fixed_axis': 1, 'coning': 2},          # coning: periodic first-order errors cancel
    'rk4': {'fixed_axis': 2, 'coning': 2},          # linear rate between samples
    'euler': {'fixed_axis': 1, 'coning': 2},
    'dcm': {'fixed_axis': 1, 'coning': 2},
    'euler_angles': {'fixed_axis': 1, 'coning': 2},
}


@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('motion', ['fixed_axis', 'coning'])
def test_convergence_order(method, motion):
    e100 = run(method, motion, 100)
    e400 = run(method, motion, 400)
    p = math.log(e100 / e400, 4)
    lo, hi = ORDER[method][motion] - 0.35, ORDER[method][motion] + 0.35
    if (method, motion) == ('euler_angles', 'fixed_axis'):
        hi = 1.6          # not yet asymptotic at 100 Hz (error 0.6 rad): the deck's point
    assert lo < p < hi, (e100, e400, p)


@pytest.mark.parametrize('method', ['exp', 'magnus4'])
def test_constant_rate_exact(method):
    assert math.degrees(run(method, 'constant_rate', 100)) < 1e-9


@pytest.mark.parametrize('method', ['exp', 'magnus4', 'magnus6'])
@pytest.mark.parametrize('motion', ['fixed_axis', 'coning'])
def test_the_pure_python_hot_path_has_the_same_orders(method, motion):
    # the twin of the compiled hot path, judged on its own against the analytic motions (the
    # twin tests hold the two equal; a bug in both would pass them, not this)
    e100 = run(method, motion, 100, seconds=20.0, cls=PurePythonIntegrator)
    e400 = run(method, motion, 400, seconds=20.0, cls=PurePythonIntegrator)
    p = math.log(e100 / e400, 4)
    assert abs(p - ORDER[method][motion]) < 0.35, (e100, e400, p)
    if method != 'magnus6':
        assert math.degrees(run(method, 'constant_rate', 100, seconds=20.0, cls=PurePythonIntegrator)) < 1e-9


@pytest.mark.parametrize('cls', [AttitudeIntegrator, PurePythonIntegrator], ids=['compiled', 'python'])
@pytest.mark.parametrize('model', ['instantaneous', 'average'])
@pytest.mark.parametrize('path', ['hot', 'slow'])
def test_what_exp_holds_over_a_step(cls, model, path):
    # the rate steps from 0 to w at sample j. instantaneous: a sample is the rate at its stamp,
    # exp holds the previous one over the interval, so the turn starts at stamp j; average: a
    # sample is the mean over the interval before it, so the turn starts at stamp j - 1.
    # Exact (a fixed axis): the angle is |w| times the time turned
    hz, j, n = 100.0, 10, 30
    w = np.array([0.3, -0.2, 0.5])
    stamps = T0 + np.round(np.arange(n) / hz * 1e9).astype(np.int64)
    extra = {'constant_dt': 1.0 / hz} if path == 'slow' else {}    # constant_dt: the full classification
    it = cls(IntegratorConfig(integrator='exp', rate_model=model, **extra))
    for k in range(n):
        assert it.update(int(stamps[k]), tuple(w) if k >= j else (0.0, 0.0, 0.0)) == 'accepted'
    start = j if model == 'instantaneous' else j - 1
    turned = (stamps[-1] - stamps[start]) * 1e-9
    q = it.q_at_stamp
    err = Rotation.from_rotvec(w * turned).inv() * Rotation.from_quat([q[1], q[2], q[3], q[0]])
    assert err.magnitude() < 1e-12


def test_magnus_accuracy_on_coning_figures():
    e = run('magnus4', 'coning', 100)
    assert e < 1e-5 and e * 100 < run('exp', 'coning', 100)


@pytest.mark.parametrize('method', METHODS)
def test_causal_output_uses_no_future_sample(method):
    # two streams that share 30 samples and then differ: the outputs up to sample 30 must be
    # equal, sample by sample and through the batch path (which sees the whole array at once)
    t = np.arange(60) / 100
    q, w = coning(t)
    w2 = w.copy()
    w2[30:] = -3.0 * w[30:] + 0.5
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    cfg = IntegratorConfig(integrator=method, initial_quaternion=tuple(q[0]))
    outs = []
    for rates in (w, w2):
        it = AttitudeIntegrator(cfg)
        seq = []
        for k in range(60):
            it.update(int(stamps[k]), tuple(rates[k]))
            seq.append(it.q_at_stamp)
        batch, _ = propagate(stamps, rates, cfg)
        outs.append((np.array(seq), batch))
    (s1, b1), (s2, b2) = outs
    assert np.array_equal(s1[:30], s2[:30]) and np.array_equal(b1[:30], b2[:30])
    assert not np.allclose(s1[31:], s2[31:])              # the futures did differ


# --- bad streams --------------------------------------------------------------------------------

def clean_stream(n=400, hz=200):
    t = np.arange(n) / hz
    _, w = coning(t)
    return [(T0 + round(x * 1e9), tuple(r), True) for x, r in zip(t, w)]


def feed(stream, **kw):
    it = AttitudeIntegrator(IntegratorConfig(**kw))
    out = [it.update(s, w, rates_valid=v) for s, w, v in stream]
    return it, out


@pytest.mark.parametrize('bad,reason', [
    ((T0 + 5, (math.nan, 0.0, 0.0), True), 'non_finite'),
    ((T0 + 5, (math.inf, 0.0, 0.0), True), 'non_finite'),
    ((T0 + 5, (0.1, 0.2, 0.3), False), 'no_rates'),
    ((0, (0.1, 0.2, 0.3), True), 'zero_stamp'),
    ((None, (9.0, 9.0, 9.0), True), 'duplicate_stamp'),
    (('back', (9.0, 9.0, 9.0), True), 'backwards_stamp'),
    ((None, (99.0, 0.0, 0.0), True), 'saturated'),
])
@pytest.mark.parametrize('method', ['magnus4', 'exp'])
def test_bad_sample_never_changes_the_attitude(bad, reason, method):
    clean = clean_stream()
    ref, _ = feed(clean, integrator=method)
    mixed = []
    for k, s in enumerate(clean):
        mixed.append(s)
        if k % 37 == 5:
            stamp = bad[0]
            if stamp is None:
                stamp = s[0] if reason == 'duplicate_stamp' else s[0] + 1
            elif stamp == 'back':
                stamp = s[0] - 3_000_000
            elif stamp != 0:
                stamp = s[0] + 1
            if reason == 'saturated':
                stamp = s[0] + 1
            mixed.append((stamp, bad[1], bad[2]))
            if reason == 'saturated':     # the next good sample must not be hidden by our stamp
                pass
    it, out = feed(mixed, integrator=method)
    n_bad = sum(1 for k in range(len(clean)) if k % 37 == 5)
    assert it.counts[reason] == n_bad
    assert out.count(reason) == n_bad
    if reason == 'saturated':
        # a rejected sample between two good ones: the result differs only by dt partition, so
        # compare with the clean run fed the same good samples
        pass
    assert Q.angle_between(it.q, ref.q) < 1e-12


def test_gap_restarts_and_time_jump_resets():
    clean = clean_stream()
    it, out = feed(clean[:100] + [(s + 2_000_000_000, w, v) for s, w, v in clean[100:]])
    assert it.counts['gap_restart'] == 1 and 'gap_restart' in out
    ref, _ = feed(clean[:100])
    # no integration across the gap: the attitude continues from sample 99 with sample 100 as a new start
    it2 = AttitudeIntegrator(IntegratorConfig(initial_attitude_source='quaternion', initial_quaternion=ref.q))
    for s, w, v in clean[100:]:
        it2.update(s + 2_000_000_000, w)
    assert Q.angle_between(it.q, it2.q) < 1e-12
    # a bag loop: stamps jump back more than time_jump_threshold -> reset, then the same result
    loop, out = feed(clean + [(s, w, v) for s, w, v in clean])
    once, _ = feed(clean)
    assert loop.counts['time_jump_reset'] == 1
    assert Q.angle_between(loop.q, once.q) < 1e-15


def test_bias_estimation_and_moving_start():
    rng = np.random.default_rng(1)
    bias = np.array([0.01, -0.02, 0.005])
    n = 400
    rest = [(T0 + k * 5_000_000, tuple(bias + 0.001 * rng.normal(size=3)), True) for k in range(n)]
    it, out = feed(rest, bias_estimation_duration=1.0)
    assert out[0] == 'initializing' and out[-1] == 'accepted'
    np.testing.assert_allclose(it.bias, bias, atol=5e-4)
    moving = [(s, tuple(np.array(w) + [0.5 * math.sin(k / 10.0), 0, 0]), v) for k, (s, w, v) in enumerate(rest)]
    with pytest.raises(StationarityError, match='moving start'):
        feed(moving, bias_estimation_duration=1.0, moving_start='raise')
    it, out = feed(moving, bias_estimation_duration=1.0)
    assert it.counts['moving_start'] >= 1 and not it.initialized


def test_accelerometer_levelling():
    from frames_kin.core.geometry.euler import quaternion_from_euler321
    q_true = quaternion_from_euler321(math.radians(12), math.radians(-7), 0.0)
    f = Q.rotate_vector(Q.conjugate(q_true), (0.0, 0.0, -9.81))
    it = AttitudeIntegrator(IntegratorConfig(initial_attitude_source='accelerometer', leveling_duration=0.2))
    for k in range(100):
        it.update(T0 + k * 5_000_000, (0.0, 0.0, 0.0), accel=f)
    assert Q.angle_between(it.q, q_true) < 1e-12


def test_earth_rate_compensation():
    lat = 45.0
    from frames_kin.core.geometry.kinematics import earth_rate_ned
    w_e = earth_rate_ned(math.radians(lat))
    # a gyro at rest, level, heading north, measures the Earth rate: w_frd_ned must be zero
    it, _ = feed([(T0 + k * 10_000_000, w_e, True) for k in range(6000)], earth_rate=True, latitude_deg=lat)
    assert Q.angle_between(it.q, (1.0, 0, 0, 0)) < 1e-12
    it, _ = feed([(T0 + k * 10_000_000, w_e, True) for k in range(6000)])
    assert Q.angle_between(it.q, (1.0, 0, 0, 0)) > 1e-4


def test_euler_angles_switches_at_gimbal_lock():
    it, out = feed([(T0 + k * 10_000_000, (0.0, 1.0, 0.0), True) for k in range(300)], integrator='euler_angles')
    assert it.counts['euler_angles_switched'] > 0
    assert Q.angle_between(it.q, Q.quaternion_from_rotation_vector((0.0, 2.99, 0.0))) < 1e-9


def test_config_errors_name_the_parameter():
    with pytest.raises(ConfigError, match="'integrator'"):
        IntegratorConfig(integrator='rk45')
    with pytest.raises(ConfigError, match="'initial_quaternion'"):
        IntegratorConfig(initial_quaternion=(2.0, 0, 0, 0))
    with pytest.raises(ConfigError, match="'max_dt'"):
        IntegratorConfig(max_dt=-1.0)


# --- batch path ------------------------------------------------------------------------------------

@pytest.mark.parametrize('method', METHODS)
def test_batch_equals_sequential(method):
    t = np.arange(3000) / 200
    _, w = coning(t)
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    cfg = IntegratorConfig(integrator=method, bias_estimation_duration=0.5, stationarity_max_std=10.0)
    q, status = propagate(stamps, w, cfg)
    it = AttitudeIntegrator(cfg)
    for k in range(len(t)):
        assert it.update(int(stamps[k]), tuple(w[k])) == status[k]
        assert np.abs(np.abs(np.dot(q[k], it.q)) - 1.0) < 1e-12


def test_batch_with_bad_samples_follows_the_rules():
    t = np.arange(1000) / 200
    _, w = coning(t)
    w[100] = np.nan
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    q, status = propagate(stamps, w, IntegratorConfig())
    assert status[100] == 'non_finite' and np.all(q[100] == q[99])
