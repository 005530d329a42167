# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The integrator's stream thresholds (core/attitude/integrator.py, the compiled hot path and
the pure-Python twin) at 0.8x and 1.2x: ``max_dt`` (a gap), ``time_jump_threshold`` (a step
back), ``max_rate`` (saturation, every axis), ``stationarity_max_std`` (the rest period).

Oracle: the generated stamps and rates themselves, measured with numpy (the gap and the step
back from ``np.diff``, the rest period's per-axis standard deviation from ``np.std``): below a
threshold the sample passes, above it the rule applies."""
import math

import numpy as np
import pytest

from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig, PurePythonIntegrator

HZ = 100.0
T0 = 1_000_000_000
CLASSES = pytest.mark.parametrize('cls', [AttitudeIntegrator, PurePythonIntegrator], ids=['compiled', 'python'])
FACTORS = pytest.mark.parametrize('factor', [0.8, 1.2])


def _feed(it, stamps, rates):
    return [it.update(int(s), tuple(float(x) for x in w)) for s, w in zip(stamps, rates)]


@CLASSES
@FACTORS
def test_a_gap_restarts_beyond_max_dt(cls, factor):
    cfg = IntegratorConfig(integrator='exp')
    stamps = T0 + np.round(np.arange(20) / HZ * 1e9).astype(np.int64)
    stamps[10:] += int(factor * cfg.max_dt * 1e9)          # a gap before sample 10
    gap = np.diff(stamps).max() * 1e-9
    assert gap == pytest.approx(factor * cfg.max_dt + 1.0 / HZ)
    status = _feed(cls(cfg), stamps, np.tile([0.1, 0.0, 0.0], (20, 1)))
    expected = 'gap_restart' if gap > cfg.max_dt else 'accepted'
    assert status[10] == expected and set(status[:10] + status[11:]) == {'accepted'}, status


@CLASSES
@FACTORS
def test_a_step_back_resets_beyond_time_jump_threshold(cls, factor):
    cfg = IntegratorConfig(integrator='magnus6')
    stamps = list(T0 + 10_000_000_000 + np.round(np.arange(20) / HZ * 1e9).astype(np.int64))
    stamps.append(stamps[-1] - int(factor * cfg.time_jump_threshold * 1e9))
    back = -np.diff(stamps)[-1] * 1e-9
    it = cls(cfg)
    status = _feed(it, stamps, np.tile([0.1, 0.2, 0.3], (21, 1)))
    if back > cfg.time_jump_threshold:
        assert status[-1] == 'time_jump_reset' and it.q_at_stamp == cfg.initial_q()
    else:
        assert status[-1] == 'backwards_stamp' and it.counts['backwards_stamp'] == 1


@CLASSES
@FACTORS
@pytest.mark.parametrize('axis', [0, 1, 2])
def test_saturation_beyond_max_rate_on_every_axis(cls, factor, axis):
    cfg = IntegratorConfig(integrator='magnus6')
    rates = np.zeros((10, 3))
    rates[-1, axis] = -factor * cfg.max_rate
    status = _feed(cls(cfg), T0 + np.arange(10) * 10_000_000, rates)
    assert status[-1] == ('saturated' if np.abs(rates[-1]).max() > cfg.max_rate else 'accepted'), status


@CLASSES
@FACTORS
def test_a_rest_period_noisier_than_stationarity_max_std_is_a_moving_start(cls, factor):
    cfg = IntegratorConfig(bias_estimation_duration=1.0)
    n = int(3.0 * HZ)
    stamps = T0 + np.round(np.arange(n) / HZ * 1e9).astype(np.int64)
    rng = np.random.default_rng(30)
    noise = rng.normal(size=(n, 3))
    window = (stamps - stamps[0]) * 1e-9 <= cfg.bias_estimation_duration     # the rest samples
    noise[window] -= noise[window].mean(axis=0)
    noise[window] /= noise[window].std(axis=0)
    bias = np.array([0.01, -0.02, 0.005])
    rates = bias + noise * factor * cfg.stationarity_max_std
    std = rates[window].std(axis=0).max()
    assert std == pytest.approx(factor * cfg.stationarity_max_std)
    it = cls(cfg)
    _feed(it, stamps, rates)
    if std > cfg.stationarity_max_std:
        assert it.counts['moving_start'] >= 1
    else:
        assert it.counts['moving_start'] == 0 and it.initialized
        assert np.abs(np.array(it.bias) - rates[window].mean(axis=0)).max() < 1e-12
    assert math.isfinite(it.q_at_stamp[0])
