# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The magnetometer heading's disturbance rejection (core/attitude/mag_heading.py and its twin in
_filter.c), on both paths: a disturbance longer than the rejection budget, and the norm and dip
thresholds at 0.8x and 1.2x.

Oracles: the first-order heading response written out analytically (after the budget the
correction goes on at 1/rejection_factor of the gain: the heading approaches the disturbed
field's azimuth with time constant rejection_factor * mag_time_constant), the budget in samples
(mag_max_rejection_time times the rate), and the generated fields' own norm and dip (numpy)."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude import mag_heading
from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import M_NED, simulate

HZ = 100.0
PATHS = pytest.mark.parametrize('pure_python', [False, True], ids=['compiled', 'python'])


def _run(mag_ned, seconds, pure_python, **aid):
    stamps, gyro, f, m, _ = simulate(seconds, hz=HZ, mag_ned=mag_ned)    # still, level, facing north
    q, _, _, _, counts = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'),
                                    AidingConfig(correction='gravity_mag', **aid), accel=f,
                                    mag_stamps=stamps, mag_fields=m, pure_python=pure_python)
    yaw = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler('ZYX')[:, 0]
    return (stamps - stamps[0]) * 1e-9, yaw, counts


@PATHS
def test_a_disturbance_longer_than_the_budget_is_used_slowly_after_it(pure_python):
    # iron nearby from 20 to 50 s: the field 30 % stronger and turned 30 deg about down. The
    # first 3 s (mag_max_rejection_time) are rejected; after that the heading goes over to the
    # disturbed azimuth at half the gain (rejection_factor 2), as written out below
    budget, t0, t1, turn = 3.0, 20.0, 50.0, math.radians(30.0)
    disturbed = 1.3 * Rotation.from_rotvec([0.0, 0.0, turn]).apply(M_NED)
    t, yaw, counts = _run(lambda s: disturbed if t0 <= s < t1 else M_NED, 60.0, pure_python,
                          mag_max_rejection_time=budget)
    assert abs(counts['mag_rejected'] - (budget * HZ + 1)) <= 3, counts
    # before and during the budget: the heading holds (within the few samples the norm's
    # low-pass takes to see the change)
    before = t < t0 + budget
    assert np.degrees(np.abs(yaw[before])).max() < 0.3
    # after it: yaw(t) = -turn (1 - exp(-(t - t_b) / (factor tau)))
    tau = AidingConfig().mag_time_constant * mag_heading.REJECTION_FACTOR
    t_b = t0 + (budget * HZ + 1) / HZ
    after = (t >= t_b) & (t < t1)
    expected = -turn * (1.0 - np.exp(-(t[after] - t_b) / tau))
    err = np.degrees(np.abs(yaw[after] - expected))
    assert err.max() < 1.0, (err.max(), np.degrees(yaw[after][-1]), np.degrees(expected[-1]))
    # the field back: the heading returns at the full gain (tau = mag_time_constant)
    back = t >= t1 + 1.0
    y_end = np.degrees(yaw[back][-1])
    assert -0.45 * np.degrees(turn) < y_end < 0.0, y_end


@PATHS
def test_a_disturbance_within_the_budget_is_rejected_whole(pure_python):
    disturbed = 1.3 * Rotation.from_rotvec([0.0, 0.0, math.radians(30.0)]).apply(M_NED)
    t, yaw, counts = _run(lambda s: disturbed if 20.0 <= s < 30.0 else M_NED, 40.0, pure_python,
                          mag_max_rejection_time=20.0)
    assert np.degrees(np.abs(yaw)).max() < 0.3
    # rejected while it lasts and until the field has agreed for MIN_UNDISTURBED_TIME again
    assert abs(counts['mag_rejected'] - (10.0 + mag_heading.MIN_UNDISTURBED_TIME) * HZ) <= 5, counts


def _field_with(norm_factor=1.0, dip_change=0.0):
    n = np.linalg.norm(M_NED)
    dip = math.asin(M_NED[2] / n) + dip_change
    return norm_factor * n * np.array([math.cos(dip), 0.0, math.sin(dip)])


@PATHS
@pytest.mark.parametrize('factor', [0.8, 1.2])
@pytest.mark.parametrize('what', ['norm', 'dip'])
def test_norm_and_dip_thresholds(what, factor, pure_python):
    # a lasting step in the field's norm or dip from 20 s on; the threshold set so that the
    # step, as numpy measures it on the generated fields, is factor times it: rejected above
    # the threshold, every field used below it
    other = _field_with(1.07) if what == 'norm' else _field_with(dip_change=math.radians(7.0))
    n0, n1 = np.linalg.norm(M_NED), np.linalg.norm(other)
    if what == 'norm':
        aid = {'mag_norm_threshold': abs(n1 / n0 - 1.0) / factor}
    else:
        step = abs(math.asin(other[2] / n1) - math.asin(M_NED[2] / n0))
        aid = {'mag_dip_threshold_deg': math.degrees(step) / factor}
    _, _, counts = _run(lambda s: other if s >= 20.0 else M_NED, 25.0, pure_python, **aid)
    if factor < 1.0:
        assert counts['mag_rejected'] == 0 and counts['mag_applied'] >= 25.0 * HZ - 2, counts
    else:       # all but the few samples the norm and dip's low-pass (current_tau) takes to follow
        assert counts['mag_rejected'] >= 0.95 * 5.0 * HZ, counts


@PATHS
@pytest.mark.parametrize('declination_deg', [-12.0, 25.0])
def test_the_declination_turns_the_heading(declination_deg, pure_python):
    # the field points to magnetic north, declination_deg east of true north; the body faces
    # magnetic north, so its heading from true north is the declination
    t, yaw, _ = _run(lambda s: M_NED, 20.0, pure_python, magnetic_declination_deg=declination_deg)
    assert math.degrees(yaw[-1]) == pytest.approx(declination_deg, abs=0.05)


@PATHS
@pytest.mark.parametrize('rate_x, ratio_x, refused', [(15.0, 0.8, False), (15.0, 1.2, True), (1.2, 2.0 / 1.5, True),
                                                      (0.8, 2.0 / 1.5, False)],
                         ids=['ratio_0.8x', 'ratio_1.2x', 'rate_1.2x', 'rate_0.8x'])
def test_the_axes_check_at_its_two_thresholds(pure_python, rate_x, ratio_x, refused):
    # a field whose azimuth turns along with the body at ratio_x * AXES_RATIO of the turn, the
    # body turning at rate_x * AXES_MIN_RATE about down: refused (mag_wrong_axes) once a quarter
    # turn is made faster than AXES_MIN_RATE with the azimuth over AXES_RATIO of it; below the
    # rate the comparison pauses (at rest the heading's jitter is noise). A 5 Hz roll wobble of
    # 6 deg/s keeps the slow turns from passing for rest (a steady turn under 2 deg/s is taken
    # for bias) while the low-passed rate stays at the turn's
    w = rate_x * mag_heading.AXES_MIN_RATE
    k = ratio_x * mag_heading.AXES_RATIO
    seconds = 1.3 * mag_heading.AXES_TURN / w       # past a quarter turn, whatever the rate
    wobble = math.radians(6.0)
    stamps, gyro, f, m, _ = simulate(seconds, hz=HZ, omega=lambda t: (wobble * math.sin(10.0 * math.pi * t), 0.0, w),
                                     mag_ned=lambda t: Rotation.from_rotvec([0.0, 0.0, k * w * t]).apply(M_NED))
    counts = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'), AidingConfig(correction='gravity_mag'),
                        accel=f, mag_stamps=stamps, mag_fields=m, pure_python=pure_python)[4]
    assert (counts['mag_wrong_axes'] > 0) == refused, counts
