# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""How real IMUs sample: both rate models against exact truth, stamp patterns drivers produce
(bunched, jittered, dropped), the gyro time offset and its estimate, and runtime changes and
attitude sets in the middle of a stream."""
import math

import numpy as np
import pytest

from frames_kin.core.attitude import magnus
from frames_kin.core.attitude.integrator import (AttitudeIntegrator, IntegratorConfig, METHODS, POLY_METHODS,
                                                 PurePythonIntegrator)
from frames_kin.core.attitude.timing import estimate_time_offset
from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.motions import coning, fixed_axis, tumbling
from frames_kin.ros.params import PARAMETERS
from frames_kin.tools.simulate import interval_means, motion, simulate

T0 = 1_700_000_000_000_000_000
DEFAULT = IntegratorConfig().integrator


def feed(cfg, stamps, rates, q0=None, cls=AttitudeIntegrator):
    it = cls(cfg)
    if q0 is not None:
        it.reset(tuple(q0))
    out = [it.update(int(s), tuple(map(float, w))) for s, w in zip(stamps, rates)]
    return it, out


def exact_run(method, f, hz, seconds, rate_model='instantaneous'):
    """Angle error (rad) after ``seconds`` on motion f sampled exactly for the rate model."""
    t = np.arange(int(round(seconds * hz)) + 1) / hz
    q, w = f(t)
    if rate_model == 'average':
        w = interval_means(f, t, 1.0 / hz)
    cfg = IntegratorConfig(integrator=method, rate_model=rate_model, initial_quaternion=tuple(q[0]))
    it, out = feed(cfg, T0 + np.round(t * 1e9).astype(np.int64), w)
    assert set(out) == {'accepted'}
    return Q.angle_between(it.q, tuple(q[-1]))


# --- the interval-average model -------------------------------------------------------------------

def test_simulated_average_samples_are_exact_means():
    # the simulator's interval means against the closed-form integral of coning's rate
    om, beta = 2 * math.pi * 1.3, math.radians(15)
    f = motion('coning')
    t = np.arange(1, 50) / 100.0
    got = interval_means(lambda x: coning(x, om=om, beta=beta), t, 0.01)
    a, b = t - 0.01, t
    s = om * math.sin(beta)
    want = np.stack([s * (np.cos(om * b) - np.cos(om * a)) / om / 0.01,
                     s * (np.sin(om * b) - np.sin(om * a)) / om / 0.01,
                     np.full_like(t, om * (math.cos(beta) - 1))], axis=1)
    np.testing.assert_allclose(got, want, atol=1e-13)
    assert f is coning


@pytest.mark.parametrize('method', METHODS)
def test_every_method_integrates_increments_under_average(method):
    # about a fixed axis the increments are exact and commute: exp is then exact, and every
    # method must converge to the truth with the order of its model
    e1 = exact_run(method, fixed_axis, 100, 10.0, 'average')
    e2 = exact_run(method, fixed_axis, 400, 10.0, 'average')
    if method in ('exp', 'magnus4', 'magnus6'):
        assert math.degrees(e1) < 1e-9 and math.degrees(e2) < 1e-9, (e1, e2)
    else:
        assert e2 < e1 and math.log(e1 / e2, 4) > 0.8, (e1, e2)


@pytest.mark.parametrize('method,order', [('magnus4', 4), ('magnus6', 6)])
@pytest.mark.parametrize('model', ['instantaneous', 'average'])
def test_magnus_orders_on_tumbling(method, order, model):
    # tumbling turns about all axes at once: no special structure helps the method
    hz = (50, 100)
    e = [exact_run(method, tumbling, h, 8.0, model) for h in hz]
    p = math.log(e[0] / e[1], 2)
    assert p > order - 0.4, (e, p)


@pytest.mark.parametrize('spc,ratio', [(33, 100.0), (20, 50.0)])
def test_default_beats_exp_on_fast_coning(spc, ratio):
    # the targets of the sampling issue: 100 Hz, 7 deg half-angle, 60 s
    f = (lambda t: coning(t, om=2 * math.pi * 100 / spc, beta=math.radians(7)))
    for model in ('instantaneous', 'average'):
        e_exp = exact_run('exp', f, 100, 60.0, model)
        e_def = exact_run(DEFAULT, f, 100, 60.0, model)
        assert e_exp / e_def >= ratio, (model, e_exp, e_def)


def test_classical_coning_algorithms_are_beaten():
    # the two- and three-sample coning algorithms (Ignagni) on increments, one update per
    # 2 or 3 samples, against the default on the same samples (average model)
    f = (lambda t: coning(t, om=2 * math.pi * 100 / 20, beta=math.radians(7)))
    hz, secs = 100, 6.0
    t = np.arange(int(hz * secs) + 1) / hz
    q, _ = f(t)
    d = interval_means(f, t, 1.0 / hz) / hz                 # increments over (t_k-1, t_k]

    def classic(n):
        qq = tuple(q[0])
        for k in range(1, len(t) - n + 1, n):
            a = d[k:k + n]
            if n == 2:
                phi = a[0] + a[1] + (2.0 / 3.0) * np.cross(a[0], a[1])
            else:
                phi = a.sum(0) + 33.0 / 80.0 * np.cross(a[0], a[2]) + 57.0 / 80.0 * np.cross(a[1], a[2] - a[0])
            qq = Q.multiply(qq, Q.quaternion_from_rotation_vector(tuple(phi)))
        return Q.angle_between(qq, tuple(q[k + n - 1]))
    ours = exact_run(DEFAULT, f, hz, secs, 'average')
    assert ours < classic(2) / 10 and ours < classic(3) / 10, (ours, classic(2), classic(3))


# --- stamp patterns ---------------------------------------------------------------------------------

def pattern(name, t, rng):
    s = t.copy()
    keep = np.ones(len(t), bool)
    if name.startswith('bunched'):
        gap = float(name.split()[1])
        for k in range(0, len(t) - 1, 2):
            s[k] = s[k + 1] - gap
    elif name == 'triplets':
        for k in range(0, len(t) - 2, 3):
            s[k], s[k + 1] = s[k + 2] - 20e-6, s[k + 2] - 10e-6
    elif name == 'jitter':
        s = s + rng.uniform(-1e-3, 1e-3, len(t))
    elif name == 'dropped':
        keep = rng.random(len(t)) > 0.1
        keep[0] = True
    return s, keep


def yaw_errors(name, method, seeds=6, noise=0.01, rate_model='instantaneous'):
    """The issue's set-up: 200 Hz, w = sin(pi t) rad/s about z, noise; yaw error after 5 s."""
    out = []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        t = np.arange(5 * 200 + 1) / 200.0
        w = np.zeros((len(t), 3))
        w[:, 2] = np.sin(np.pi * t)
        w += noise * rng.normal(size=w.shape)
        s, keep = pattern(name, t, rng)
        it, out_st = feed(IntegratorConfig(integrator=method, rate_model=rate_model),
                          T0 + np.round(s[keep] * 1e9).astype(np.int64), w[keep])
        assert set(out_st) == {'accepted'}, set(out_st)
        yaw = 2.0 * math.atan2(it.q[3], it.q[0])
        out.append(math.degrees(yaw - (1.0 - math.cos(5 * math.pi)) / math.pi))
    return np.array(out)


PATTERNS = ['regular', 'bunched 1e-5', 'bunched 1e-4', 'bunched 1e-3', 'triplets', 'jitter', 'dropped']


@pytest.mark.parametrize('name', PATTERNS)
@pytest.mark.parametrize('method', sorted(POLY_METHODS))
def test_magnus_never_much_worse_than_exp_on_any_stamp_pattern(name, method):
    # Measured before the spacing rule: magnus4 -20.96 deg with 10 us bunches (exp -0.09).
    # "Much worse" here: more than 1.3x exp's error + 0.005 deg, RMS over 6 noise seeds; and
    # the same rule without noise (then only the stamps' own errors remain).
    for model in ('instantaneous', 'average'):
        for noise, seeds in ((0.01, 6), (0.0, 1)):
            ours = yaw_errors(name, method, seeds=seeds, noise=noise, rate_model=model)
            ref = yaw_errors(name, 'exp', seeds=seeds, noise=noise, rate_model=model)
            rms_o, rms_r = np.sqrt(np.mean(ours ** 2)), np.sqrt(np.mean(ref ** 2))
            assert rms_o <= 1.3 * rms_r + 0.005, (model, noise, rms_o, rms_r, ours)


def test_spacing_rule_falls_back_and_keeps_order_on_even_stamps():
    h = [(k * 0.01, 0.0, 0.0, 1.0) for k in range(6)]
    assert magnus.usable_window(h, 6, False) == 6
    bunched = h[:4] + [(0.05 - 1e-5, 0, 0, 1.0), (0.05, 0, 0, 1.0)]      # last two 10 us apart
    assert magnus.usable_window(bunched, 6, False) == 2
    dropped = [h[0], h[1], h[2], (0.04, 0, 0, 1), (0.05, 0, 0, 1), (0.06, 0, 0, 1)]
    assert magnus.usable_window(dropped, 6, False) == 4     # a 2x interval: the cubic, not the quintic


# --- time offset -------------------------------------------------------------------------------------

@pytest.mark.parametrize('model', ['instantaneous', 'average'])
def test_time_offset_estimate_recovers_a_known_lag(model):
    # a simulated gyro whose samples describe the motion 3.7 ms before their stamps
    hz, lag = 200.0, 3.7e-3
    t = np.arange(0, 40, 1 / hz)
    f = motion('manoeuvre')
    q, _ = f(t)
    _, w = f(t - lag)
    if model == 'average':
        w = interval_means(f, t - lag, 1 / hz)
    w = w + np.array([0.01, -0.02, 0.005])                 # a bias: fitted by the estimate
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    off, d = estimate_time_offset(stamps, w, stamps, q, rate_model=model)
    assert off == pytest.approx(-lag, abs=2e-4), d


def test_time_offset_moves_the_output_to_the_stamp():
    # samples that lag by 4 ms, integrated with gyro_time_offset -4 ms: the attitude at each
    # stamp matches the truth at that stamp far better than without
    hz, lag = 200.0, 4e-3
    t = np.arange(0, 20, 1 / hz)
    q, _ = motion('manoeuvre')(t)
    _, w = motion('manoeuvre')(t - lag)
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    errs = {}
    for off in (0.0, -lag):
        cfg = IntegratorConfig(gyro_time_offset=off, initial_quaternion=tuple(q[0]))
        it = AttitudeIntegrator(cfg)
        qq, _, codes = it.run(stamps, w)
        errs[off] = float(np.max(Q.angle_between(qq[200:], q[200:])))
    assert errs[-lag] < errs[0.0] / 20, errs


# --- runtime changes and sets mid-stream ----------------------------------------------------------------

CHANGES = {
    'integrator': None, 'rate_model': 'average', 'gyro_time_offset': -0.004,
    'initial_attitude_source': 'accelerometer', 'initial_euler_deg': (0.0, 0.0, 90.0),
    'initial_quaternion': (0.0, 0.0, 0.0, 1.0), 'leveling_duration': 0.2,
    'gyro_bias': (0.01, -0.02, 0.0), 'bias_estimation_duration': 0.3, 'stationarity_max_std': 0.5,
    'earth_rate': True, 'latitude_deg': 45.0, 'constant_dt': 0.005, 'max_dt': 0.2,
    'time_jump_threshold': 2.0, 'max_rate': 30.0, 'dcm_orthonormalize_every': 5,
}


def test_every_runtime_parameter_is_covered():
    runtime = {n for n, v in PARAMETERS.items() if not v[2]} & set(IntegratorConfig.__dataclass_fields__)
    assert runtime == set(CHANGES), runtime ^ set(CHANGES)


@pytest.mark.parametrize('cls', [AttitudeIntegrator, PurePythonIntegrator])
@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('name', sorted(CHANGES))
def test_runtime_change_mid_stream_continues_without_a_jump(cls, method, name):
    # The node died on the next sample after SetParameters (AttributeError _q_start for
    # magnus4, IndexError for exp/rk4): the change must apply and integration go on.
    t = np.arange(400) / 200.0
    _, w = coning(t)
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    it = cls(IntegratorConfig(integrator=method))
    for k in range(200):
        it.update(int(stamps[k]), tuple(w[k]))
    before = it.q_at_stamp
    value = CHANGES[name] if name != 'integrator' else METHODS[(METHODS.index(method) + 1) % len(METHODS)]
    kw = {name: value}
    if name == 'initial_attitude_source':
        kw['initial_euler_deg'] = (0.0, 0.0, 0.0)
    cfg = IntegratorConfig(integrator=method, **kw) if name != 'integrator' else IntegratorConfig(integrator=value)
    it.reconfigure(cfg)
    assert it.config == cfg
    assert Q.angle_between(it.q_at_stamp, before) < 1e-12          # no jump at the change
    prev = it.q_at_stamp
    statuses = [it.update(int(stamps[k]), tuple(w[k])) for k in range(200, 400)]
    assert set(statuses) <= {'accepted', 'initializing', 'saturated'}, set(statuses)
    # the step right after the change is a normal step (|w| dt is about 0.03 rad here)
    assert Q.angle_between(it.q_at_stamp, prev) < 1.0
    if name == 'gyro_bias':
        assert it.bias == cfg.gyro_bias
    if name == 'bias_estimation_duration':
        assert it.initialized            # a finished start is not repeated mid-stream


@pytest.mark.parametrize('method', METHODS)
def test_compiled_and_python_twins_agree_across_a_change(method):
    t = np.arange(300) / 200.0
    _, w = coning(t)
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    runs = []
    for cls in (AttitudeIntegrator, PurePythonIntegrator):
        it = cls(IntegratorConfig(integrator=method))
        out = []
        for k in range(300):
            if k == 150:
                it.reconfigure(IntegratorConfig(integrator=method, rate_model='average', gyro_time_offset=-0.002))
            out.append((it.update(int(stamps[k]), tuple(w[k])), it.q_at_stamp))
        runs.append(out)
    assert runs[0] == runs[1]


@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('when', ['after_reset', 'after_gap', 'after_time_jump', 'in_rest'])
def test_set_attitude_always_holds(method, when):
    # Found in use: a set two or three samples after a reset was overwritten by the start-up
    # re-integration (yaw stayed 0).
    cfg = IntegratorConfig(integrator=method, bias_estimation_duration=0.5 if when == 'in_rest' else 0.0,
                           stationarity_max_std=1.0)
    it = AttitudeIntegrator(cfg)
    s = T0
    for k in range(50):
        it.update(s + k * 5_000_000, (0.0, 0.0, 0.0))
    s += 50 * 5_000_000
    if when == 'after_reset':
        it.reset()
    elif when == 'after_gap':
        s += 2_000_000_000
    elif when == 'after_time_jump':
        s -= 100_000_000_000
    for k in range(2):
        it.update(s + k * 5_000_000, (0.0, 0.0, 0.0))
    from frames_kin.core.geometry.euler import quaternion_from_euler321
    q90 = quaternion_from_euler321(0.0, 0.0, math.radians(90))
    it.set_attitude(q90)
    for k in range(2, 200):
        it.update(s + k * 5_000_000, (0.0, 0.0, 0.0))
    assert Q.angle_between(it.q_at_stamp, q90) < 1e-9, (when, it.euler321)


def test_simulate_average_then_replay_average_is_exact(tmp_path):
    from frames_kin.tools.replay import main as replay
    from frames_kin.tools.simulate import main as sim
    bag = tmp_path / 'avg'
    assert sim(['tumbling', '-o', str(bag), '--rate', '100', '--duration', '10', '--rate-model', 'average']) == 0
    params = tmp_path / 'p.yaml'
    params.write_text('/**:\n  ros__parameters:\n    rate_model: average\n')
    assert replay([str(bag), '--params', str(params), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                   '--at', '1,5,10', '--tolerance-deg', '1e-4']) == 0
    # the same samples read as instantaneous rates are half a sample late: far off
    assert replay([str(bag), '--truth-topic', '/ground_truth/pose', '--init-from-truth',
                   '--tolerance-deg', '1e-4']) == 1
    t, q, w = simulate('tumbling', 100, 1.0, rate_model='average')
    t2, q2, w2 = simulate('tumbling', 100, 1.0)
    assert np.array_equal(q, q2) and not np.allclose(w, w2)
