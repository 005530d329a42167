# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The orientation uncertainty the aiding publishes (``inclination_stddev``, ``heading_stddev``;
core/attitude/aiding.py and its twin in _filter.c), checked on both sides: neither too small
nor too large.

Known sigma: a gyro bias drawn per seed from N(0, bias_sigma_init^2) on each axis, with nothing
that measures it (no specific force for the inclination; online_bias off for the heading, whose
axis gravity does not see), so the error after T seconds is b T, exactly N(0, (sigma_init T)^2)
over the seeds. The share of errors within 1 sigma and 2 sigma of what the filter publishes must
be near 68.3 % and 95.4 %: bounds at 4 binomial standard deviations of the seeds' count (a
sigma twice too large puts 95 % within 1 sigma, half as large 38 %). The seeds are fixed, so the
test is deterministic; the bounds say any other seeds would pass too.

Where the aiding holds the attitude, the uncertainty is drawn to the floors the parameters give
(accel_stddev_floor_deg, mag_stddev_floor_deg; docs/aiding.md): checked on both sides as well."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import norm

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import G, simulate, wobble

HZ = 20.0                     # the growth is exact per step: the rate does not matter
SECONDS = 2.0
SEEDS = 300
PATHS = pytest.mark.parametrize('pure_python', [False, True], ids=['compiled', 'python'])
P1, P2 = norm.cdf(1.0) - norm.cdf(-1.0), norm.cdf(2.0) - norm.cdf(-2.0)


def _band(p, n):
    half = 4.0 * math.sqrt(p * (1.0 - p) / n)
    return p - half, p + half


def _assert_two_sided(z, what):
    # z: errors over their published sigma, one per seed (and axis)
    n = z.size
    inside1, inside2 = np.mean(np.abs(z) <= 1.0), np.mean(np.abs(z) <= 2.0)
    lo1, hi1 = _band(P1, n)
    lo2, hi2 = _band(P2, n)
    assert lo1 <= inside1 <= hi1, f'{what}: {inside1:.3f} within 1 sigma, expected {lo1:.3f}..{hi1:.3f}'
    assert lo2 <= inside2 <= min(hi2, 1.0), f'{what}: {inside2:.3f} within 2 sigma, expected {lo2:.3f}..{hi2:.3f}'


def _runs(with_accel, pure_python, **aid):
    n = int(SECONDS * HZ)
    t = np.arange(n) / HZ
    stamps = (1_000_000_000 + np.round(t * 1e9)).astype(np.int64)
    a = AidingConfig(correction='gravity', **aid)
    rng = np.random.default_rng(20261220)
    errors, sigmas = [], []
    for _ in range(SEEDS):
        b = rng.normal(0.0, a.bias_sigma_init, 3)
        gyro = np.tile(b, (n, 1))                       # still and level: the gyro reads its bias
        f = np.tile([0.0, 0.0, -G], (n, 1)) if with_accel else None
        q, _, _, sd, _ = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'), a, accel=f,
                                    explicit_initial=True, pure_python=pure_python)
        # the error of the last attitude about the world's axes (the truth is the identity)
        errors.append(Rotation.from_quat(q[-1, [1, 2, 3, 0]]).as_rotvec())
        sigmas.append(sd[-1])
    return np.array(errors), np.array(sigmas)


@PATHS
def test_inclination_sigma_is_neither_too_small_nor_too_large(pure_python):
    # no specific force: the horizontal bias tilts the attitude unseen
    err, sd = _runs(False, pure_python)
    assert np.all(sd[:, 0] > 0.0)
    _assert_two_sided((err[:, :2] / sd[:, [0]]).ravel(), 'inclination per axis')


@PATHS
def test_heading_sigma_is_neither_too_small_nor_too_large(pure_python):
    # gravity corrects the tilt, nothing the heading; the vertical bias turns it unseen
    err, sd = _runs(True, pure_python, online_bias=False)
    assert np.all(sd[:, 1] > 0.0)
    _assert_two_sided(err[:, 2] / sd[:, 1], 'heading')


@PATHS
def test_aided_sigmas_settle_at_the_floors(pure_python):
    # a bias known to 1e-9 rad/s: nothing grows, so the aided variances settle at the floors
    # (the correction's gain over 100 s of tau 3 s and 9 s leaves less than 1e-4 of the start)
    stamps, gyro, f, m, _ = simulate(100.0, hz=10.0, omega=wobble)
    a = AidingConfig(correction='gravity_mag', accel_stddev_floor_deg=0.7, mag_stddev_floor_deg=3.0,
                     bias_sigma_init=1e-9, online_bias=False)
    _, _, _, sd, _ = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'), a, accel=f,
                                mag_stamps=stamps, mag_fields=m, pure_python=pure_python)
    incl, head = np.degrees(sd[-1])
    assert incl == pytest.approx(0.7, rel=1e-3) and head == pytest.approx(3.0, rel=1e-3), (incl, head)
