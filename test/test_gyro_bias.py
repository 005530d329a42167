# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The online gyro bias (core/attitude/gyro_bias.py and its twin in _filter.c): the steady-state
uncertainty the measurement variances are built for.

Oracle: the scalar Kalman recursion solved by hand. With growth V per step and measurement
variance w = s^4 / V + s^2, the steady state P = (P + V) w / (P + V + w) is exactly P = s^2
(put P = s^2: both sides are s^2), whatever the sample rate: at rest s = bias_sigma_rest."""
import math

import numpy as np
import pytest

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.gyro_bias import BiasEstimator
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import simulate

I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@pytest.mark.parametrize('hz', [50.0, 400.0])
def test_at_rest_the_uncertainty_settles_at_bias_sigma_rest(hz):
    a = AidingConfig()
    kf = BiasEstimator(a.bias_sigma_init, a.bias_forgetting_time, a.bias_clip, a.bias_sigma_motion,
                       a.bias_vertical_factor, a.bias_sigma_rest)
    for _ in range(int(60 * hz)):
        kf.update(1.0 / hz, I3, (0.0, 0.0, 0.0), True)
    assert np.sqrt(np.diag(kf.P)) == pytest.approx([a.bias_sigma_rest] * 3, rel=1e-4)


@pytest.mark.parametrize('pure_python', [False, True], ids=['compiled', 'python'])
def test_at_rest_the_heading_sigma_grows_at_bias_sigma_rest(pure_python):
    # still with gravity only: rest is detected, the vertical bias's sigma settles at
    # bias_sigma_rest, and the unaided heading's sigma grows by exactly that per second
    stamps, gyro, f, _, _ = simulate(40.0, hz=50.0)
    a = AidingConfig(correction='gravity')
    _, _, _, sd, _ = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'), a, accel=f,
                                pure_python=pure_python)
    t = (stamps - stamps[0]) * 1e-9
    late = t > 30.0
    slope = np.polyfit(t[late], sd[late, 1], 1)[0]
    assert slope == pytest.approx(a.bias_sigma_rest, rel=0.02), (math.degrees(slope), math.degrees(a.bias_sigma_rest))
