# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The magnetometer queue across a jump back of the stamps (a bag loop, a driver restart), on
both loops of the filter (the compiled one and its pure-Python twin), against the exact truth.

A node receives the fields of the new pass before or after the IMU message that jumps, as two
DDS topics happen to deliver them; either way every field of the new pass must be used, and a
single field with a wild stamp must not stop the magnetometer."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import incl_head_deg, simulate, wobble

LOOP_S = 8.0
HZ = 200.0


def _looped():
    # two passes of the same recording: the second one's stamps jump back to the first's
    s, g, f, m, Rt = simulate(LOOP_S, hz=HZ, omega=wobble, R0=Rotation.from_euler('ZYX', [40, 5, -10], degrees=True))
    return (np.concatenate((s, s)), np.concatenate((g, g)), np.concatenate((f, f)), np.concatenate((m, m)),
            Rotation.concatenate([Rt, Rt]))


def _run(stamps, gyro, f, ms, mf, mb, pure):
    return filter_run(stamps, gyro, IntegratorConfig(rate_model='average'), AidingConfig(correction='gravity_mag'),
                      accel=f, mag_stamps=ms, mag_fields=mf, mag_before=mb, pure_python=pure)


@pytest.mark.parametrize('pure', [False, True], ids=['compiled', 'python'])
@pytest.mark.parametrize('ahead', [0, 1, 10, 50], ids=lambda a: f'fields_{a}_samples_ahead')
def test_fields_of_a_new_pass_are_used_whichever_arrives_first(pure, ahead):
    stamps, gyro, f, m, Rt = _looped()
    n = len(stamps)
    # field k arrives `ahead` samples before IMU sample k (0: just after the IMU sample before it)
    mb = np.maximum(np.arange(n) + 1 - ahead, 0)
    q, status, _, _, counts = _run(stamps, gyro, f, stamps, m, mb, pure)
    assert counts['time_jump_reset'] == 1 and counts['mag_out_of_order'] == 0
    # every field of both passes is used or judged, none lost to the jump (with ahead 0 the
    # last one arrives after the last IMU sample)
    assert counts['mag_applied'] + counts['mag_rejected'] + counts['mag_stale'] == n - (ahead == 0)
    assert counts['mag_stale'] <= ahead + 1
    # and the second pass finds north again: its heading as good as the first pass's
    incl, head = incl_head_deg(Rotation.from_quat(q[:, [1, 2, 3, 0]]), Rt)
    half = n // 2
    assert head[half - 1] < 0.5 and head[-1] < 0.5, (head[half - 1], head[-1])
    assert abs(head[-1] - head[half - 1]) < 0.05


@pytest.mark.parametrize('pure', [False, True], ids=['compiled', 'python'])
def test_a_field_with_a_wild_stamp_does_not_stop_the_magnetometer(pure):
    s, g, f, m, Rt = simulate(LOOP_S, hz=HZ, omega=wobble, R0=Rotation.from_euler('ZYX', [40, 5, -10], degrees=True))
    ms = s.copy()
    ms[100] = 5                                   # 1 s after the epoch: far back, not a new pass
    q, _, _, _, counts = _run(s, g, f, ms, m, None, pure)
    assert counts['mag_out_of_order'] == 0 and counts['time_jump_reset'] == 0
    assert counts['mag_applied'] + counts['mag_rejected'] == len(s) - 2       # not the wild one, nor the last
    _, head = incl_head_deg(Rotation.from_quat(q[:, [1, 2, 3, 0]]), Rt)
    assert head[-1] < 0.5


@pytest.mark.parametrize('pure', [False, True], ids=['compiled', 'python'])
def test_a_small_step_back_is_out_of_order(pure):
    # the threshold: a field back by less than time_jump_threshold (1 s) is refused, one back
    # by more is parked for a new pass (and, with no IMU jump following, never used)
    s, g, f, m, _ = simulate(4.0, hz=HZ, omega=wobble)
    for back, out_of_order in ((800_000_000, 1), (1_200_000_000, 0)):
        ms = s.copy()
        ms[400] = ms[399] - back
        *_, counts = _run(s, g, f, ms, m, None, pure)
        assert counts['mag_out_of_order'] == out_of_order, back
        assert counts['mag_applied'] + counts['mag_rejected'] == len(s) - 2
