# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The heading loop's integral term (``mag_bias_time_constant``: the vertical gyro bias learned
from the heading corrections; core/attitude/aiding.py ``_heading_bias`` and its twin in
_filter.c), on every filter path, against the simulated truth: the bias put into the gyro and
the true heading (issue 32 item 3)."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import D2R, filter_run, incl_head_deg, M_NED, simulate

HZ = 100.0
Z_BIAS = 0.01                   # rad/s about the body's z (down when level)
TAU = AidingConfig().mag_time_constant

pytestmark = pytest.mark.usefixtures('filter_path')


def _run(seconds, rate_deg, rest_s=0.0, hard_iron=0.0, **aid):
    """(t s, heading error deg, learned bias rad/s (N, 3)) of a turn about down at ``rate_deg``
    after ``rest_s`` of rest, the gyro off by Z_BIAS about z; ``hard_iron``: an offset of that
    share of the horizontal field (its azimuth then wobbles with the heading)."""
    w = rate_deg * D2R
    h = hard_iron * math.hypot(M_NED[0], M_NED[1]) * np.array([0.6, 0.8, 0.0])
    stamps, gyro, f, m, Rt = simulate(seconds, HZ, omega=lambda t: (0.0, 0.0, 0.0 if t < rest_s else w),
                                      bias=(0.0, 0.0, Z_BIAS), R0=Rotation.from_euler('ZYX', [40, 3, -2], degrees=True))
    q, _, w_out, _, _ = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'),
                                   AidingConfig(correction='gravity_mag', **aid), accel=f, mag_stamps=stamps,
                                   mag_fields=m + h)
    head = incl_head_deg(Rotation.from_quat(q[:, [1, 2, 3, 0]]), Rt)[1]
    return (stamps - stamps[0]) * 1e-9, head, gyro - w_out


def test_a_slow_turn_learns_the_vertical_bias():
    # 10 deg/s from the start, no rest: the bias about the vertical is learned (within 10 %) and
    # the heading settles within 1 deg; without the integral term the correction leaves a lag
    # that does not go away (part of the bias reaches the horizontal axes through the tilt)
    t, head, b = _run(50.0, 10.0)
    assert head[t > 32.0].max() < 1.0, head[t > 32.0].max()
    assert abs(b[-1, 2] - Z_BIAS) < 0.1 * Z_BIAS, b[-1]
    t, head0, b0 = _run(50.0, 10.0, mag_bias_time_constant=0.0)
    assert head0[t > 40.0].min() > 3.0 and b0[-1, 2] < 0.5 * Z_BIAS, (head0[t > 40.0].min(), b0[-1])


def test_a_fast_turn_does_not_learn_it():
    # 30 deg/s, past HEADING_BIAS_MAX_RATE (20 deg/s): the same as without the integral term
    # (on real data the disagreement there is mostly the tilt error under the dip)
    t, head, b = _run(50.0, 30.0)
    t, head0, b0 = _run(50.0, 30.0, mag_bias_time_constant=0.0)
    assert np.array_equal(head, head0) and np.array_equal(b, b0)
    assert head[t > 40.0].min() > 3.0 and b[-1, 2] < 0.5 * Z_BIAS


def test_after_a_rest_the_field_moves_the_bias_little():
    # 15 s at rest measure the bias; then a slow turn with a hard-iron offset of 30 % of the
    # horizontal field: its azimuth wobbles by up to 17 deg with the heading, which is magnetic
    # error, not bias. The gain goes with what the rest left unknown: the bias stays within 5 %
    t, head, b = _run(60.0, 10.0, rest_s=15.0, hard_iron=0.3)
    late = t > 20.0
    assert np.abs(b[late, 2] - Z_BIAS).max() < 0.05 * Z_BIAS, (b[late, 2].min(), b[late, 2].max())
