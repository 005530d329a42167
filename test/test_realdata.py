# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The real recordings (../shared/data/real): first the harness reproduces the data README's
own figures (so its start sample, bias window and stamp matching are those of the README),
then each method is held to independent bounds: those figures, and `exp` on the same samples."""
import pytest

from frames_kin.core.attitude.integrator import IntegratorConfig
from support.env import require_data
from support.realdata import README_FIGURES, recording

DEFAULT = IntegratorConfig().integrator
NAMES = sorted(README_FIGURES)


@pytest.fixture(scope='module', params=NAMES)
def rec(request):
    require_data()
    return recording(request.param)


def test_harness_reproduces_the_readme_figures(rec):
    # exp, rest-period bias, from the first truth sample, nearest truth sample to motion + T
    got = rec.errors_at(rec.run('exp'))
    want = README_FIGURES[rec.name]
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert abs(g - w) <= 0.01, (rec.name, got, want)


@pytest.mark.parametrize('model', ['instantaneous', 'average'])
@pytest.mark.parametrize('with_offset', [False, True])
def test_default_no_worse_than_exp_once_the_bias_is_fitted(rec, model, with_offset):
    # Over every truth sample. The rest-period bias leaves a drift of several degrees that
    # neither method controls, so a coning term of 0.005 deg can raise or lower that RMS by
    # chance; with the constant bias fitted to the truth for each method, what is left is the
    # integration (docs/accuracy.md has both tables).
    off = rec.time_offset(model) if with_offset else 0.0
    ours, _ = rec.rms_fitted_bias(DEFAULT, model, off)
    ref, _ = rec.rms_fitted_bias('exp', model, off)
    assert ours <= ref + 1e-3, (rec.name, model, off, ours, ref)


@pytest.mark.parametrize('model', ['instantaneous', 'average'])
@pytest.mark.parametrize('with_offset', [False, True])
def test_default_guard_against_exp_with_the_rest_bias(rec, model, with_offset):
    # The rule is judged above, with the fitted bias (issue 29 item 4, option (a)). With the
    # rest-period bias the default keeps a guard: no worse than exp by more than 0.1 % of exp's
    # RMS, in every sample model and with or without the offset.
    off = rec.time_offset(model) if with_offset else 0.0
    ours, ref = rec.rms(rec.run(DEFAULT, model, off)), rec.rms(rec.run('exp', model, off))
    assert ours <= ref * 1.001, (rec.name, model, off, ours, ref)


def test_default_against_the_readme_figures(rec):
    # The README's figures are exp's; at single instants the gyro-to-truth lag decides which
    # way a more accurate method moves (docs/accuracy.md), so each figure may be exceeded by
    # the published instant-wise margin of the integrator issue, 0.03 deg.
    got = rec.errors_at(rec.run(DEFAULT))
    for g, w in zip(got, README_FIGURES[rec.name]):
        assert g <= w + 0.03, (rec.name, got)


def test_time_offset_estimate_is_stable_and_helps_exp(rec):
    # the lag found from the truth's own rates is between 0 and 1.5 samples on these sensors,
    # and shifting by it improves the plain exp result against the same truth
    off = rec.time_offset('instantaneous')
    period = float((rec.imu_t[-1] - rec.imu_t[0]) / (len(rec.imu_t) - 1)) * 1e-9
    assert -1.5 * period < off < 0.0, off
    assert rec.rms(rec.run('exp', offset=off)) < rec.rms(rec.run('exp'))


def test_change_detection_of_the_published_figures(rec):
    # Change detection, not accuracy: the default's figures as published in docs/accuracy.md
    # (2 decimals). A change of the integrator that moves one by more than 0.02 deg fails here.
    published = {'broad_02_undisturbed_slow_rotation_B': (1.18, 1.37, 3.71, 6.32),
                 'broad_11_undisturbed_slow_translation_B': (0.99, 2.49, 3.92, 7.37),
                 'repoimu_tstick': (1.18, 1.03, 1.01)}[rec.name]
    got = rec.errors_at(rec.run(DEFAULT))
    for g, p in zip(got, published):
        assert abs(g - p) <= 0.02, (rec.name, got)
