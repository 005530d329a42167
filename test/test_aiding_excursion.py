# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The acceleration gate of the aiding (``accel_rejection_deg`` on; core/attitude/aiding.py):
excursions held for seconds, and its two limits, ``accel_release_velocity`` and
``accel_rejection_time``, at 0.8x and 1.2x.

Oracles: the horizontal velocity the generated accelerations add up to (numpy's cumulative
sum), the excursion's length in samples, and the exact truth of the simulated motion."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import incl_head_deg, simulate

HZ = 100.0
T0 = 5.0                         # the excursion starts here (s)
GATE = 5.0                       # accel_rejection_deg


def _pulse(residual=0.0):
    # 2 m/s^2 north for 0.5 s (11.5 deg off vertical: beyond the gate), then 0.5 m/s^2 back
    # (2.9 deg: within it, also once the held samples are fed) until the velocity is down to
    # `residual` (m/s)
    down = (1.0 - residual) / 0.5

    def acc(t):
        s = t - T0
        return (2.0 if 0.0 <= s < 0.5 else -0.5 if 0.5 <= s < 0.5 + down else 0.0, 0.0, 0.0)
    return acc


def _run(acc, seconds, **aid):
    stamps, gyro, f, _, Rt = simulate(seconds, hz=HZ, accel_ned=acc)
    q, _, _, _, counts = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'),
                                    AidingConfig(correction='gravity', accel_rejection_deg=GATE, **aid), accel=f)
    a = np.array([acc(t) for t in (stamps - stamps[0]) * 1e-9])
    v = np.cumsum(a[:, 0]) / HZ              # the velocity the samples add up to (m/s, north)
    return incl_head_deg(Rotation.from_quat(q[:, [1, 2, 3, 0]]), Rt)[0], counts, v


def test_an_acceleration_held_for_seconds_is_dropped_after_the_rejection_time():
    # 2 m/s^2 north for 4 s (a vehicle speeding up to 8 m/s): the excursion lasts beyond
    # accel_rejection_time (2 s); its samples are dropped once that has passed, counted, and
    # the inclination never takes them in
    incl, counts, _ = _run(lambda t: (2.0 if T0 <= t < T0 + 4.0 else 0.0, 0.0, 0.0), 15.0)
    limit = AidingConfig().accel_rejection_time
    # every sample off by more than the gate (numpy on the generated accelerations), the first
    # limit s of them in one excursion, the rest in a second one that ends in a lasting velocity
    stamps, _, f, _, _ = simulate(15.0, hz=HZ, accel_ned=lambda t: (2.0 if T0 <= t < T0 + 4.0 else 0.0, 0.0, 0.0))
    off = int(np.count_nonzero(np.degrees(np.arccos(-f[:, 2] / np.linalg.norm(f, axis=1))) > GATE))
    assert off == 4.0 * HZ and limit < 4.0
    assert off <= counts['accel_rejected'] <= off + 2, counts
    assert incl.max() < 0.3, incl.max()
    # the samples after the drop that are still off start another excursion: rejected too
    incl_open, c_open, _ = _run(lambda t: (2.0 if T0 <= t < T0 + 4.0 else 0.0, 0.0, 0.0), 15.0,
                                accel_rejection_time=600.0)
    assert c_open['accel_rejected'] == 0 and incl_open.max() < 0.3   # still held at the end: never fed


@pytest.mark.parametrize('factor', [0.8, 1.2])
def test_release_velocity_at_each_side(factor):
    # up to 1 m/s and back: the velocity left over (numpy's sum of the generated accelerations)
    # is factor x accel_release_velocity; below it the held samples are used after all
    # (nothing counted), above it they are dropped after accel_rejection_time (5 s here)
    release = 0.2
    residual = factor * release
    incl, counts, v = _run(_pulse(residual), 15.0, accel_release_velocity=release, accel_rejection_time=5.0)
    assert v[-1] == pytest.approx(residual, abs=0.011)
    if factor < 1.0:
        assert counts['accel_rejected'] == 0, counts
    else:
        assert counts['accel_rejected'] > 0.5 * 5.0 * HZ, counts


@pytest.mark.parametrize('factor', [0.8, 1.2])
def test_rejection_time_at_each_side(factor):
    # an excursion whose velocity is back (below the release velocity) after `back` s: with the
    # excursion factor x accel_rejection_time long it is used (0.8) or dropped first (1.2)
    release = AidingConfig().accel_release_velocity
    _, _, v = _run(_pulse(), 10.0)
    back = (np.nonzero(v >= release)[0][-1] + 1) / HZ - T0     # the first sample slow again
    assert 1.5 < back < 2.5
    incl, counts, _ = _run(_pulse(), 10.0, accel_rejection_time=back / factor)
    if factor < 1.0:
        assert counts['accel_rejected'] == 0, counts
    else:
        assert counts['accel_rejected'] > 0, counts
