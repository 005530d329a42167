# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The rest detector (core/attitude/rest.py and its twin in _filter.c): each threshold at 0.8x
and 1.2x of what the generated samples show.

Oracle: numpy statistics of the samples themselves (the largest distance of a vibration from
its mean, the mean rate of a steady turn, the length of a still stretch); the expected outcome
is rest below the threshold and no rest above. The filter path is judged by what rest does to
the output: at rest the low-passed rate is the bias measurement, so the bias-corrected rate goes
to zero; in motion a vertical bias (or a steady turn) stays in it."""
import math

import numpy as np
import pytest

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.core.attitude.rest import RestDetector

G = 9.81
HZ = 200.0
D2R = math.pi / 180.0
BIAS_Z = 0.5 * D2R                  # a vertical gyro bias: only rest measures it
TAU = 0.5                           # rest_time_constant's default
GYRO_THR = 2.0 * D2R                # rest_gyro_threshold's default
ACCEL_THR = 0.5                     # rest_accel_threshold's default (m/s^2)
MAX_RATE = 2.0 * D2R                # bias_clip's default, the rest detector's max_rate


def _vibration(amplitude, seconds=10.0):
    # 25 Hz (8 samples a cycle, its peaks sampled), far above the low-pass's cut-off (0.45 Hz)
    t = np.arange(int(seconds * HZ)) / HZ
    return t, amplitude * np.sin(2.0 * math.pi * 25.0 * t)


def _max_distance(x, skip_s=2.0):
    # the largest distance of the samples from their mean, past the low-pass's start
    x = x[int(skip_s * HZ):]
    return float(np.max(np.linalg.norm(x - x.mean(axis=0), axis=1)))


def _scenario(kind, factor):
    """(t, gyro (N, 3), specific force (N, 3), rest options, expected rest at the end). The
    threshold is set so that the samples' own statistic is ``factor`` times it."""
    seconds = 10.0
    n = int(seconds * HZ)
    t = np.arange(n) / HZ
    gyro = np.tile([0.0, 0.0, BIAS_Z], (n, 1))
    f = np.tile([0.0, 0.0, -G], (n, 1))
    opts = {}
    if kind == 'accel':
        _, v = _vibration(0.5)
        f[:, 0] += v
        opts['rest_accel_threshold'] = _max_distance(f) / factor
    elif kind == 'gyro':
        _, v = _vibration(0.03)
        gyro[:, 0] += v
        opts['rest_gyro_threshold'] = _max_distance(gyro) / factor
    elif kind == 'max_rate':
        gyro[:, 2] = 1.5 * D2R              # a slow steady turn, level
        opts['bias_clip'] = float(np.mean(gyro[:, 2])) / factor
    elif kind == 'min_duration':
        seconds = 5.0                       # judged at 5 s: still from the start
        n = int(seconds * HZ)
        t, gyro, f = t[:n], gyro[:n], f[:n]
        opts['rest_min_duration'] = factor * float(t[-1] - t[0])
    return t, gyro, f, opts, factor < 1.0


KINDS = ('accel', 'gyro', 'max_rate', 'min_duration')


@pytest.mark.parametrize('factor', [0.8, 1.2])
@pytest.mark.parametrize('kind', KINDS)
def test_the_detector_says_rest_below_each_threshold_and_not_above(kind, factor):
    t, gyro, f, opts, expected = _scenario(kind, factor)
    a = AidingConfig(correction='gravity', **opts)
    r = RestDetector(a.rest_time_constant, a.rest_gyro_threshold, a.rest_accel_threshold, a.rest_min_duration,
                     a.bias_clip)
    for k in range(len(t)):
        dt = 0.0 if k == 0 else float(t[k] - t[k - 1])
        r.gyro(tuple(gyro[k]), dt)
        r.accel(tuple(f[k]), dt)
    assert r.at_rest is expected, (kind, factor, opts, r.steady_t)


@pytest.mark.parametrize('pure_python', [False, True], ids=['compiled', 'python'])
@pytest.mark.parametrize('factor', [0.8, 1.2])
@pytest.mark.parametrize('kind', KINDS)
def test_rest_below_each_threshold_measures_the_bias_in_the_filter(kind, factor, pure_python):
    t, gyro, f, opts, expected = _scenario(kind, factor)
    stamps = (1_000_000_000 + np.round(t * 1e9)).astype(np.int64)
    _, _, w, _, _ = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'),
                               AidingConfig(correction='gravity', **opts), accel=f, pure_python=pure_python)
    true_z = float(np.mean(gyro[:, 2]))     # what a rest measurement takes out of the rate
    wz = float(np.mean(w[-20:, 2]))
    if expected:
        assert abs(wz) < 0.1 * true_z, (kind, factor, wz, true_z)
    else:
        assert abs(wz - true_z) < 0.05 * true_z, (kind, factor, wz, true_z)
