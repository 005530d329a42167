# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled twin of the aided filter's batch loop (core/_filter.c) against its Python
original, sample for sample and bit for bit: on messy simulated streams that reach every
branch (bad samples, gaps, a bag loop, rest, missing and bad specific force, magnetometer
samples invalid, out of order, stale, disturbed, at another rate) and on a real BROAD trial."""
import math
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.aiding import AidingConfig, AttitudeFilter, FILTER_COUNTS
from frames_kin.core.batch import filter_run
from frames_kin.core.integrator import IntegratorConfig
from test_aiding import _broad, BROAD, simulate, wobble  # noqa: I100,I201
from test_kernels import need_kernels  # noqa: F401  (a fixture)


def messy_aided_stream(seed, seconds=40.0, hz=200.0, jitter=False):
    """Stamps, rates, specific force, validity and magnetometer samples with every class of
    trouble the filter handles, at known places."""
    rng = np.random.default_rng(seed)
    stamps, gyro, f, m, _ = simulate(seconds, hz, omega=lambda t: wobble(t) if t > 4.0 else (0.0, 0.0, 0.0),
                                     bias=(0.002, -0.001, 0.0015))
    n = stamps.size
    if jitter:                               # stamps that wander by up to 0.2 ms
        stamps = stamps + rng.integers(-200_000, 200_000, n)
    gyro, f, valid = gyro.copy(), f.copy(), np.ones(n, dtype=bool)
    for k in rng.choice(np.arange(20, n), 120, replace=False):
        kind = rng.integers(8)
        if kind == 0:
            gyro[k, 0] = math.nan
        elif kind == 1:
            gyro[k, 2] = 99.0                                    # saturated
        elif kind == 2:
            stamps[k] = stamps[k - 1]                            # duplicate
        elif kind == 3:
            valid[k] = False                                     # covariance[0] == -1
        elif kind == 4:
            f[k] = math.nan                                      # specific force missing
        elif kind == 5:
            f[k] = 0.0
        elif kind == 6:
            f[k] *= 3.0                                          # a shake
        else:
            stamps[k] = 0
    stamps[n // 2:] += 2_000_000_000                             # a gap past max_dt
    stamps[3 * n // 4:] -= 30_000_000_000                        # a bag loop: time jumps back
    # magnetometer: every other IMU sample, 1 ms before it, with a disturbance and bad samples
    idx = np.arange(0, n, 2)
    ms, mf = stamps[idx] - 1_000_000, m[idx].copy()
    mf[len(idx) // 5: len(idx) // 4] *= 1.8                      # iron nearby
    mf[7] = math.nan
    mf[9] = 0.0
    ms[11] = ms[10]                                              # out of order
    # one second without IMU samples: the fields of it are stale when the next one comes
    keep = np.ones(n, dtype=bool)
    keep[n // 3: n // 3 + int(hz)] = False
    stamps, gyro, f, valid = stamps[keep], gyro[keep], f[keep], valid[keep]
    return stamps, gyro, f, valid, ms, mf


CASES = {
    'gravity': ({}, {'correction': 'gravity'}, {}),
    'gravity_mag': ({}, {'correction': 'gravity_mag'}, {}),
    'gravity_mag jittered stamps': ({}, {'correction': 'gravity_mag'}, {'jitter': True}),
    'magnus6 instantaneous, time offset': ({'integrator': 'magnus6', 'rate_model': 'instantaneous',
                                            'gyro_time_offset': -0.004}, {'correction': 'gravity_mag'}, {}),
    'exp': ({'integrator': 'exp'}, {'correction': 'gravity_mag'}, {}),
    'rk4 (every sample on the slow path)': ({'integrator': 'rk4'}, {'correction': 'gravity_mag'}, {}),
    'no online bias, no mag rejection': ({}, {'correction': 'gravity_mag', 'online_bias': False,
                                              'mag_rejection': False}, {}),
    'rest bias and a declination': ({'bias_estimation_duration': 2.0},
                                    {'correction': 'gravity_mag', 'magnetic_declination_deg': -12.5}, {}),
}


def both(stamps, gyro, cfg, aid, **kw):
    c = filter_run(stamps, gyro, cfg, aid, **kw)
    p = filter_run(stamps, gyro, cfg, aid, pure_python=True, **kw)
    return c, p


def assert_identical(c, p):
    for name, a, b in zip(('q', 'status', 'w', 'stddev'), c[:4], p[:4]):
        if name == 'status':
            bad = np.nonzero(a != b)[0]
        else:
            bad = np.nonzero(~(a == b).all(axis=1))[0]
        assert bad.size == 0, f'{name} differs first at sample {bad[0]}: compiled {a[bad[0]]}, python {b[bad[0]]}'
    assert c[4] == p[4]


@pytest.mark.parametrize('case', list(CASES))
@pytest.mark.parametrize('seed', [1, 2])
def test_compiled_filter_is_bit_identical_to_python(need_kernels, case, seed):  # noqa: F811
    icfg, acfg, skw = CASES[case]
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(seed, **skw)
    cfg, aid = IntegratorConfig(**icfg), AidingConfig(**acfg)
    assert AttitudeFilter(cfg, aid).compiled_batch
    c, p = both(stamps, gyro, cfg, aid, accel=f, rates_valid=valid, mag_stamps=ms, mag_fields=mf)
    assert_identical(c, p)
    counts = c[4]
    # the stream reached what it was made for
    assert counts['time_jump_reset'] >= 1 and counts['gap_restart'] >= 1 and counts['accel_missing'] >= 10
    assert min(counts[k] for k in ('non_finite', 'saturated', 'duplicate_stamp', 'no_rates', 'zero_stamp')) >= 1
    if acfg['correction'] == 'gravity_mag':
        assert min(counts[k] for k in ('mag_applied', 'mag_invalid', 'mag_out_of_order', 'mag_stale')) >= 1
        assert counts['mag_rejected'] >= (0 if acfg.get('mag_rejection') is False else 10)


def test_explicit_start_and_no_specific_force(need_kernels):  # noqa: F811
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(3)
    cfg, aid = IntegratorConfig(), AidingConfig(correction='gravity_mag')
    q0 = tuple(Rotation.from_euler('xyz', [10, -5, 30], degrees=True).as_quat()[[3, 0, 1, 2]])
    c, p = both(stamps, gyro, cfg, aid, accel=f, mag_stamps=ms, mag_fields=mf, initial_q=q0)
    assert_identical(c, p)
    c, p = both(stamps, gyro, cfg, aid, mag_stamps=ms, mag_fields=mf, explicit_initial=True)
    assert_identical(c, p)
    assert c[4]['accel_missing'] > 0.9 * stamps.size


def test_compiled_filter_is_bit_identical_on_broad(need_kernels):  # noqa: F811
    imu, mag, _, _ = _broad(BROAD[1])
    body = Rotation.from_rotvec([math.pi, 0.0, 0.0])            # imu_link (flu) on frd
    cfg = IntegratorConfig(rate_model='average')
    c, p = both(imu.stamps, body.apply(imu.rates), cfg, AidingConfig(correction='gravity_mag'),
                accel=body.apply(imu.accel), mag_stamps=mag.stamps, mag_fields=body.apply(mag.fields))
    assert_identical(c, p)
    # the field is taken as the reference once the rig turns (after the 33 s rest)
    assert c[4]['mag_applied'] > 0.6 * len(imu.stamps) and c[4]['mag_rejected'] > 0


def test_the_gate_takes_the_python_loop(need_kernels):  # noqa: F811
    aid = AidingConfig(correction='gravity', accel_rejection_deg=5.0)
    assert not AttitudeFilter(IntegratorConfig(), aid).compiled_batch
    assert not AttitudeFilter(IntegratorConfig(), AidingConfig()).compiled_batch      # none: propagate
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(4, seconds=12.0)
    c, p = both(stamps, gyro, IntegratorConfig(), aid, accel=f)
    assert_identical(c, p)


def test_counts_and_inputs_survive(need_kernels):  # noqa: F811
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(5, seconds=12.0)
    refs = [sys.getrefcount(x) for x in (stamps, gyro, f, ms, mf)]
    cfg, aid = IntegratorConfig(), AidingConfig(correction='gravity_mag')
    for _ in range(3):
        q, status, _, _, counts = filter_run(stamps, gyro, cfg, aid, accel=f, mag_stamps=ms, mag_fields=mf)
    assert [sys.getrefcount(x) for x in (stamps, gyro, f, ms, mf)] == refs
    assert set(FILTER_COUNTS) <= set(counts) and counts['accepted'] == int(np.isin(
        status, ('accepted', 'initializing', 'time_jump_reset', 'gap_restart')).sum())
    assert np.isfinite(q).all() and np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def test_bad_arguments_raise(need_kernels):  # noqa: F811
    from frames_kin.core._native import kernels
    it = AttitudeFilter(IntegratorConfig(), AidingConfig(correction='gravity')).it
    with pytest.raises(TypeError, match='IntegratorBase'):
        kernels.filter_batch(object(), (), (0, 0, 4, 2), *([None] * 10), {})
    with pytest.raises(ValueError, match='numbers are needed'):
        kernels.filter_batch(it, (1.0,), (0, 0, 4, 2), *([None] * 10), {})
    f = AttitudeFilter(IntegratorConfig(), AidingConfig(correction='gravity'))
    n = 5
    args = [np.zeros(n, np.int64), np.zeros((n, 3)), None, None, np.zeros(0, np.int64), np.zeros((0, 3)),
            np.zeros((n, 4)), np.zeros((n, 3)), np.zeros((n, 2)), np.zeros(n - 1, np.int8), {'accepted': 0}]
    with pytest.raises(ValueError, match='code_out'):
        kernels.filter_batch(f.it, f._kernel_params(), (0, 0, 4, 2), *args)
