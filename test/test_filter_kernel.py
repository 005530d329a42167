# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled twins of the aided filter (core/_filter.c), the batch loop and the per-sample step
(``FilterState``, what the node runs), against the Python step, sample for sample and bit for
bit: on messy simulated streams that reach every branch (bad samples, gaps, a bag loop, rest,
missing and bad specific force, magnetometer samples invalid, out of order, stale, disturbed,
at another rate), across resets, set attitudes and parameter changes, and on a real BROAD trial."""
import math
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig, AttitudeFilter, FILTER_COUNTS
from frames_kin.core.attitude.batch import _mag_before, filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from support.aiding import BROAD, broad_trial, simulate, wobble


def messy_aided_stream(seed, seconds=40.0, hz=200.0, jitter=False, mag_offset_ns=-1_000_000, R0=None):
    """Stamps, rates, specific force, validity and magnetometer samples with every class of
    trouble the filter handles, at known places. ``mag_offset_ns``: the fields' stamps against
    the IMU sample they go with (0: the same stamp, as BROAD has them)."""
    rng = np.random.default_rng(seed)
    stamps, gyro, f, m, _ = simulate(seconds, hz, omega=lambda t: wobble(t) if t > 4.0 else (0.0, 0.0, 0.0),
                                     bias=(0.002, -0.001, 0.0015), R0=R0)
    n = stamps.size
    if jitter:                               # stamps that wander by up to 0.2 ms
        stamps = stamps + rng.integers(-200_000, 200_000, n)
    gyro, f, valid = gyro.copy(), f.copy(), np.ones(n, dtype=bool)
    zero = []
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
            zero.append(k)
    stamps[n // 2:] += 2_000_000_000                             # a gap past max_dt
    jump = 3 * n // 4
    stamps[jump:] -= 5_000_000_000         # a bag loop: time jumps back, and passes its old stamps
    gyro[jump - 10: jump, 1] = math.nan   # their fields are still queued when the filters reset
    stamps[zero] = 0
    # magnetometer: every other IMU sample, with a disturbance and bad samples
    idx = np.arange(0, n, 2)
    ms, mf = stamps[idx] + mag_offset_ns, m[idx].copy()
    mf[len(idx) // 5: len(idx) // 4] *= 1.8                      # iron nearby
    mf[7] = math.nan
    mf[9] = 0.0
    mf[13] = 1e-160                                              # a norm that underflows
    ms[11] = ms[10]                                              # out of order
    # one second without IMU samples: the fields of it are stale when the next one comes,
    # one of them exactly mag_max_age (0.5 s) old, which is not stale yet
    gap = slice(n // 3, n // 3 + int(hz))
    after = stamps[gap.stop]
    j = np.searchsorted(ms, after - 500_000_000)
    ms[j] = after - 500_000_000
    keep = np.ones(n, dtype=bool)
    keep[gap] = False
    stamps, gyro, f, valid = stamps[keep], gyro[keep], f[keep], valid[keep]
    # a field from 10 s before the first IMU sample: stale when the first step comes
    ms, mf = np.concatenate(([stamps[0] - 10_000_000_000], ms)), np.concatenate((m[:1], mf))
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
    'fields at the IMU stamps': ({}, {'correction': 'gravity_mag'}, {'mag_offset_ns': 0}),
    'fields that arrive 8 IMU samples late': ({}, {'correction': 'gravity_mag'}, {'late': 8}),
    'declination near 180 deg (heading wraps)': ({}, {'correction': 'gravity_mag',
                                                      'magnetic_declination_deg': 175.0}, {}),
    'upside down at the start': ({}, {'correction': 'gravity_mag'},
                                 {'R0': Rotation.from_rotvec([math.pi, 0.0, 0.0])}),
    'levelled from the accelerometer, constant_dt': ({'initial_attitude_source': 'accelerometer',
                                                      'constant_dt': 0.005}, {'correction': 'gravity'}, {}),
    'earth rate': ({'earth_rate': True, 'latitude_deg': 45.0}, {'correction': 'gravity_mag'}, {}),
}


def both(stamps, gyro, cfg, aid, **kw):
    """The compiled batch and the Python loop; the compiled per-sample step is held to the Python
    step on the same stream on the way (``assert_steps_identical``), and gives the batch's outputs."""
    c = filter_run(stamps, gyro, cfg, aid, **kw)
    p = filter_run(stamps, gyro, cfg, aid, pure_python=True, **kw)
    s = assert_steps_identical(stamps, gyro, cfg, aid, **kw)
    assert_identical(s, c)
    return c, p


def _bits(x):
    # floats by their bits (a -0.0 for a 0.0 counts, NaN equals NaN), recursively
    if isinstance(x, float):
        return x.hex()
    if isinstance(x, (tuple, list)):
        return tuple(_bits(v) for v in x)
    return x


def step_trace(stamps, gyro, cfg, aid, pure, accel=None, rates_valid=None, mag_stamps=None, mag_fields=None,
               mag_before=None, explicit_initial=False, initial_q=None, events=None):
    """The per-sample loop as the node runs it (``add_mag`` before the IMU sample each field came
    before, then ``update``), recording after every call all that the node, its diagnostics and the
    replay read from the filter. ``events``: {sample index: f(filter)} called before that sample."""
    flt = AttitudeFilter(cfg, aid, explicit_initial or initial_q is not None, pure_python=pure)
    assert flt.compiled_step is (flt.compiled_batch and not pure)
    if initial_q is not None:
        flt.reset(tuple(initial_q))
    n = len(stamps)
    ms = np.zeros(0, np.int64) if mag_stamps is None else np.asarray(mag_stamps, np.int64)
    mb = _mag_before(np.asarray(stamps, np.int64), ms, mag_before)
    st, r = np.asarray(stamps).tolist(), np.asarray(gyro, float).tolist()
    a = None if accel is None else np.asarray(accel, float).tolist()
    ok = [True] * n if rates_valid is None else np.asarray(rates_valid, bool).tolist()
    mf, ms, mb = ([] if mag_fields is None else np.asarray(mag_fields, float).tolist()), ms.tolist(), mb.tolist()
    rows, j = [], 0
    for k in range(n):
        if events and k in events:
            events[k](flt)
        while j < len(ms) and mb[j] <= k:
            rows.append(('mag', flt.add_mag(ms[j], mf[j]), flt.mag_received, flt.counts['mag_invalid'],
                         flt.counts['mag_out_of_order']))
            j += 1
        status = flt.update(st[k], r[k], None if a is None else a[k], ok[k])
        rows.append((status, flt.q_at_stamp, flt.angular_velocity, flt.inclination_stddev, flt.heading_stddev,
                     flt.gyro_bias, flt.heading_offset, flt.mag_received, flt.stamp_ns, flt.initialized,
                     flt.last_dt, flt.last_message, tuple(flt.counts.items())))
    return rows, flt


def assert_steps_identical(stamps, gyro, cfg, aid, events=None, **kw):
    """The compiled per-sample step against the Python step, every recorded value after every call
    bit for bit; returns the step's outputs as filter_run's ``(q, status, w, stddev, counts)``."""
    rc, fc = step_trace(stamps, gyro, cfg, aid, False, events=events, **kw)
    rp, _ = step_trace(stamps, gyro, cfg, aid, True, events=events, **kw)
    assert len(rc) == len(rp)
    for i, (c, p) in enumerate(zip(rc, rp)):
        assert _bits(c) == _bits(p), f'call {i} differs: compiled {c}, python {p}'
    imu = [row for row in rc if row[0] != 'mag']
    return (np.array([row[1] for row in imu]).reshape(-1, 4), np.array([row[0] for row in imu]),
            np.array([row[2] for row in imu]).reshape(-1, 3), np.array([row[3:5] for row in imu]).reshape(-1, 2),
            dict(fc.counts))


def assert_identical(c, p):
    for name, a, b in zip(('q', 'status', 'w', 'stddev'), c[:4], p[:4]):
        if name == 'status':
            bad = np.nonzero(a != b)[0]
        else:                                # the bits: a -0.0 for a 0.0 counts, NaN equals NaN
            bad = np.nonzero(~(a.view(np.uint64) == b.view(np.uint64)).all(axis=1))[0]
        assert bad.size == 0, f'{name} differs first at sample {bad[0]}: compiled {a[bad[0]]}, python {b[bad[0]]}'
    assert c[4] == p[4]


class BranchCount:
    """Counts, in the Python twin, the samples that reach the branches a stream is made for."""

    def __init__(self, monkeypatch):
        from frames_kin.core.attitude import aiding, mag_heading
        self.hits = {'wrap': 0, 'upside_down': 0, 'stale': 0, 'late': 0}
        wrap, mul, apply = mag_heading._wrap, aiding.multiply_tuples, aiding.AttitudeFilter._apply_mags
        state_at = aiding.AttitudeFilter._state_at

        def counted_wrap(a):
            self.hits['wrap'] += abs(a) > math.pi
            return wrap(a)

        def counted_mul(p, q):
            self.hits['upside_down'] += tuple(p) == (0.0, 1.0, 0.0, 0.0)
            return mul(p, q)

        def counted_apply(flt, t_at):
            stale = flt.counts['mag_stale']
            apply(flt, t_at)
            self.hits['stale'] += flt.counts['mag_stale'] > stale

        def counted_state_at(flt, s):
            h = flt._hist                       # levelled with an earlier state than the last
            self.hits['late'] += len(h) > 1 and h[-2][0] >= s
            return state_at(flt, s)
        monkeypatch.setattr(aiding.AttitudeFilter, '_state_at', counted_state_at)
        monkeypatch.setattr(mag_heading, '_wrap', counted_wrap)
        monkeypatch.setattr(aiding, 'multiply_tuples', counted_mul)
        monkeypatch.setattr(aiding.AttitudeFilter, '_apply_mags', counted_apply)


@pytest.mark.parametrize('case', list(CASES))
@pytest.mark.parametrize('seed', [1, 2])
def test_compiled_filter_is_bit_identical_to_python(need_kernels, monkeypatch, case, seed):
    icfg, acfg, skw = CASES[case]
    skw = dict(skw)
    late = skw.pop('late', 0)
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(seed, **skw)
    # arrival: the stamp rule's IMU sample, or `late` samples after it
    mb = np.minimum(_mag_before(stamps, ms, None) + late, len(stamps))
    cfg, aid = IntegratorConfig(**icfg), AidingConfig(**acfg)
    assert AttitudeFilter(cfg, aid).compiled_batch
    branches = BranchCount(monkeypatch)
    c, p = both(stamps, gyro, cfg, aid, accel=f, rates_valid=valid, mag_stamps=ms, mag_fields=mf, mag_before=mb)
    assert_identical(c, p)
    if late:
        assert branches.hits['late'] > 0
    if 'wraps' in case:
        assert branches.hits['wrap'] > 0
    if 'upside down' in case:
        assert branches.hits['upside_down'] > 0
    if 'bias_estimation_duration' in icfg:     # the old field waits out the rest period
        assert branches.hits['stale'] > 0
    counts = c[4]
    # the stream reached what it was made for
    assert counts['time_jump_reset'] >= 1 and counts['accel_missing'] >= 10
    assert counts['gap_restart'] >= (0 if 'constant_dt' in icfg else 1)    # constant_dt has no gaps
    assert min(counts[k] for k in ('non_finite', 'saturated', 'duplicate_stamp', 'no_rates', 'zero_stamp')) >= 1
    if acfg['correction'] == 'gravity_mag':
        assert min(counts[k] for k in ('mag_applied', 'mag_invalid', 'mag_out_of_order', 'mag_stale')) >= 1
        assert counts['mag_rejected'] >= (0 if acfg.get('mag_rejection') is False else 10)


def test_explicit_start_and_no_specific_force(need_kernels):
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(3)
    cfg, aid = IntegratorConfig(), AidingConfig(correction='gravity_mag')
    q0 = tuple(Rotation.from_euler('xyz', [10, -5, 30], degrees=True).as_quat()[[3, 0, 1, 2]])
    c, p = both(stamps, gyro, cfg, aid, accel=f, mag_stamps=ms, mag_fields=mf, initial_q=q0)
    assert_identical(c, p)
    c, p = both(stamps, gyro, cfg, aid, mag_stamps=ms, mag_fields=mf, explicit_initial=True)
    assert_identical(c, p)
    assert c[4]['accel_missing'] > 0.9 * stamps.size


def test_the_step_stays_the_twin_across_resets_set_attitudes_and_parameter_changes(need_kernels):
    # the node's runtime calls between samples: parameter changes (one that rebuilds the compiled
    # state, one of the integrator only, one to the excursion gate, which the compiled step does
    # not run, and back, to gravity only and to none and back), the set-attitude and reset services
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(6, seconds=24.0)
    n = len(stamps)
    cfg, mag = IntegratorConfig(), {'correction': 'gravity_mag'}
    q_set = tuple(Rotation.from_euler('xyz', [5, 10, -40], degrees=True).as_quat()[[3, 0, 1, 2]])
    compiled = []

    def change(icfg=None, **aid):
        def go(flt):
            flt.reconfigure(icfg or flt.config, AidingConfig(**aid))
            compiled.append(flt.compiled_step)
        return go
    events = {n // 10: change(mag_time_constant=5.0, **mag),
              n // 6: change(IntegratorConfig(integrator='magnus4', time_jump_threshold=2.0), mag_time_constant=5.0,
                             **mag),
              n // 5: lambda flt: flt.set_attitude(q_set),
              n // 4: change(accel_rejection_deg=5.0, **mag),
              2 * n // 5: change(**mag),
              n // 2 + 7: lambda flt: flt.reset(),
              3 * n // 5: change(correction='gravity'),
              2 * n // 3: change(**mag),
              7 * n // 10: change(correction='none'),
              4 * n // 5: change(**mag)}
    assert_steps_identical(stamps, gyro, cfg, AidingConfig(**mag), events=events, accel=f, rates_valid=valid,
                           mag_stamps=ms, mag_fields=mf)
    # the compiled run went over to the Python step and back (the Python run's entries follow)
    assert compiled[:8] == [True, True, False, True, True, True, False, True]


def test_compiled_filter_is_bit_identical_in_a_slow_turn_with_a_z_bias(need_kernels):
    # the heading loop's integral term learns only in turns of 2-20 deg/s, after a quarter turn
    # has found the field's axes: this stream lives there (a roll wobble keeps it off rest)
    stamps, gyro, f, m, _ = simulate(40.0, hz=100.0, omega=lambda t: (0.2 * math.sin(3.0 * t), 0.0, math.radians(10.0)),
                                     bias=(0.0, 0.0, 0.01), R0=Rotation.from_euler('ZYX', [40, 3, -2], degrees=True))
    c, p = both(stamps, gyro, IntegratorConfig(rate_model='average'), AidingConfig(correction='gravity_mag'), accel=f,
                mag_stamps=stamps[::2], mag_fields=m[::2])
    assert_identical(c, p)
    learned = (gyro - c[2])[-1, 2]                       # the bias in use at the end: it ran
    assert abs(learned - 0.01) < 0.002, learned


def test_compiled_filter_is_bit_identical_on_broad(need_kernels):
    imu, mag, _, _ = broad_trial(BROAD[1])
    body = Rotation.from_rotvec([math.pi, 0.0, 0.0])            # imu_link (flu) on frd
    cfg = IntegratorConfig(rate_model='average')
    c, p = both(imu.stamps, body.apply(imu.rates), cfg, AidingConfig(correction='gravity_mag'),
                accel=body.apply(imu.accel), mag_stamps=mag.stamps, mag_fields=body.apply(mag.fields))
    assert_identical(c, p)
    # an undisturbed trial: every field is used, from the 33 s rest at the start on (issue 32
    # item 2), but the last, stamped with the last IMU sample, which arrives after it, and those
    # of the first 5 s of fast turns, which confirm the reference learned at rest
    applied, rejected = c[4]['mag_applied'], c[4]['mag_rejected']
    rate = (len(imu.stamps) - 1) / ((imu.stamps[-1] - imu.stamps[0]) * 1e-9)
    assert applied + rejected == len(mag.stamps) - 1 and abs(rejected / rate - 5.0) < 0.05, (applied, rejected)


def test_the_gate_takes_the_python_loop(need_kernels):
    aid = AidingConfig(correction='gravity', accel_rejection_deg=5.0)
    assert not AttitudeFilter(IntegratorConfig(), aid).compiled_batch
    assert not AttitudeFilter(IntegratorConfig(), AidingConfig()).compiled_batch      # none: propagate
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(4, seconds=12.0)
    c, p = both(stamps, gyro, IntegratorConfig(), aid, accel=f)
    assert_identical(c, p)


def test_counts_and_inputs_survive(need_kernels):
    stamps, gyro, f, valid, ms, mf = messy_aided_stream(5, seconds=12.0)
    refs = [sys.getrefcount(x) for x in (stamps, gyro, f, ms, mf)]
    cfg, aid = IntegratorConfig(), AidingConfig(correction='gravity_mag')
    for _ in range(3):
        q, status, _, _, counts = filter_run(stamps, gyro, cfg, aid, accel=f, mag_stamps=ms, mag_fields=mf)
    assert [sys.getrefcount(x) for x in (stamps, gyro, f, ms, mf)] == refs
    assert set(FILTER_COUNTS) <= set(counts) and counts['accepted'] == int(np.isin(
        status, ('accepted', 'initializing', 'time_jump_reset', 'gap_restart')).sum())
    assert np.isfinite(q).all() and np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize('pure', [False, True])
def test_the_step_refuses_unreadable_arguments_and_keeps_its_state(need_kernels, pure):
    # a rate, specific force or field that is not 3 numbers is an error in both steps, and
    # changes nothing; rates marked invalid are never read (no_rates), whatever they hold
    stamps, gyro, f, m, _ = simulate(2.0)
    flt = AttitudeFilter(IntegratorConfig(), AidingConfig(correction='gravity_mag'), pure_python=pure)
    assert flt.compiled_step is not pure
    for k in range(200):
        flt.add_mag(int(stamps[k]), m[k])
        flt.update(int(stamps[k]), gyro[k], f[k])
    before = (flt.q_at_stamp, flt.inclination_stddev, flt.heading_stddev, dict(flt.counts))
    t = int(stamps[200])
    for call in (lambda: flt.update(t, (0.1, 0.2)), lambda: flt.update(t, (0.0, 0.0, 0.0), (1.0, 2.0)),
                 lambda: flt.update(t, 'abc'), lambda: flt.add_mag(t, (1e-5, 0.0))):
        with pytest.raises((TypeError, ValueError)):
            call()
    assert (flt.q_at_stamp, flt.inclination_stddev, flt.heading_stddev, dict(flt.counts)) == before
    assert flt.update(t, None, None, False) == 'no_rates' and flt.counts['no_rates'] == before[3]['no_rates'] + 1
    assert flt.update(t, gyro[200], f[200]) == 'accepted'


def test_bad_arguments_raise(need_kernels):
    from frames_kin.core._native import kernels
    it = AttitudeFilter(IntegratorConfig(), AidingConfig(correction='gravity')).it
    with pytest.raises(TypeError, match='IntegratorBase'):
        kernels.filter_batch(object(), (), (0, 0, 4, 2, 10), *([None] * 11), {})
    with pytest.raises(ValueError, match='numbers are needed'):
        kernels.filter_batch(it, (1.0,), (0, 0, 4, 2, 10), *([None] * 11), {})
    f = AttitudeFilter(IntegratorConfig(), AidingConfig(correction='gravity'))
    n = 5
    args = [np.zeros(n, np.int64), np.zeros((n, 3)), None, None, np.zeros(0, np.int64), np.zeros((0, 3)),
            np.zeros(0, np.int64), np.zeros((n, 4)), np.zeros((n, 3)), np.zeros((n, 2)), np.zeros(n - 1, np.int8),
            {'accepted': 0}]
    with pytest.raises(ValueError, match='code_out'):
        kernels.filter_batch(f.it, f._kernel_params(), (0, 0, 4, 2, 10), *args)
    from frames_kin.core.attitude.integrator import STATUS_CODE, STATUSES
    good = (f.it, f._kernel_params(), (0, 0, 4, 2, 10), STATUS_CODE, STATUSES, FILTER_COUNTS, {})
    with pytest.raises(TypeError, match='IntegratorBase'):
        kernels.FilterState(object(), *good[1:])
    with pytest.raises(ValueError, match='numbers are needed'):
        kernels.FilterState(f.it, (1.0,), *good[2:])
    with pytest.raises(ValueError, match='count names'):
        kernels.FilterState(*good[:5], FILTER_COUNTS[1:], {})
    with pytest.raises(ValueError, match='index statuses'):
        kernels.FilterState(f.it, f._kernel_params(), (0, 0, 4, 2, 99), *good[3:])


def test_a_run_that_raises_raises_the_same_in_both(need_kernels):
    from frames_kin.core.errors import StationarityError
    stamps, gyro, f, m, _ = simulate(6.0, omega=wobble)            # moving during the rest period
    cfg = IntegratorConfig(bias_estimation_duration=2.0, moving_start='raise')
    msgs = []
    for pure in (False, True):
        with pytest.raises(StationarityError) as e:
            filter_run(stamps, gyro, cfg, AidingConfig(correction='gravity'), accel=f, pure_python=pure)
        msgs.append(str(e.value))
    assert msgs[0] == msgs[1]


@pytest.mark.parametrize('pure', [False, True])
def test_bad_inputs_raise_the_same_typed_error(pure):
    from frames_kin.core.errors import InvalidInputError
    stamps, gyro, f, m, _ = simulate(1.0)
    aid = AidingConfig(correction='gravity_mag')

    def run(**kw):
        args = {'stamps_ns': stamps, 'rates': gyro, 'accel': f, 'mag_stamps': stamps, 'mag_fields': m}
        args.update(kw)
        return filter_run(config=IntegratorConfig(), aiding=aid, pure_python=pure, **args)
    for kw, match in (({'rates': gyro.T}, 'rates must have shape'), ({'accel': f[:-1]}, 'accel must have shape'),
                      ({'mag_fields': m.ravel()}, 'mag_fields must have shape'),
                      ({'stamps_ns': stamps.astype(float)}, 'integer nanoseconds'),
                      ({'mag_fields': None}, 'together'), ({'rates_valid': np.ones(3)}, 'rates_valid')):
        with pytest.raises(InvalidInputError, match=match):
            run(**kw)
    # rates_valid is a truth value per sample in both loops (0.5 counts as valid)
    assert run(rates_valid=np.full(stamps.size, 0.5))[4]['no_rates'] == 0
