# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Gravity and magnetometer aiding (core/attitude/aiding.py).

Oracles: exact truth of simulated motions (scipy rotations, the rates held over each interval
so the propagation is exact), the `vqf` library on the same real samples, `ahrs`' Madgwick for
imu_tools' filter, and the shared BROAD trials scored with BROAD's own metrics, written here
with scipy."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig, initial_attitude_explicit
from frames_kin.core.attitude.batch import propagate
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.core.errors import ConfigError
# filter_run and AttitudeFilter on the path of filter_path: the exact-truth cases run on every path
from support.aiding import (AttitudeFilter, BROAD, broad_score, broad_trial, D2R, filter_run, incl_head_deg, M_NED,
                            R_ENU_NED, R_FRD_IMU, simulate, wobble)
from support.env import DATA, require_data


def run(stamps, gyro, f, m=None, explicit=False, q0=None, **aid):
    cfg = IntegratorConfig(rate_model='average')
    q, status, w, sd, counts = filter_run(stamps, gyro, cfg, AidingConfig(**aid), accel=f,
                                          mag_stamps=None if m is None else stamps, mag_fields=m,
                                          explicit_initial=explicit, initial_q=q0)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]), sd, counts


# -- configuration -------------------------------------------------------------------------

def test_config_refuses_bad_values_naming_them():
    for bad, match in (({'correction': 'kalman'}, 'correction'), ({'accel_time_constant': 0.0}, 'accel_time'),
                       ({'magnetic_declination_deg': 200.0}, 'declination'), ({'online_bias': 1}, 'online_bias'),
                       ({'mag_norm_threshold': math.nan}, 'mag_norm'), ({'accel_rejection_deg': 90.0}, 'rejection')):
        with pytest.raises(ConfigError, match=match):
            AidingConfig(**bad)
    assert not initial_attitude_explicit({'initial_attitude_source': 'auto'})
    assert initial_attitude_explicit({'initial_quaternion': [0.0, 1.0, 0.0, 0.0]})
    assert initial_attitude_explicit({'initial_attitude_source': 'accelerometer'})


@pytest.mark.usefixtures('filter_path')
def test_correction_none_is_the_integrator_bit_for_bit():
    stamps, gyro, f, _, _ = simulate(5.0, omega=wobble, bias=(0.01, -0.02, 0.005))
    cfg = IntegratorConfig()
    q_ref, st_ref = propagate(stamps, gyro, cfg, accel=f)
    q, st, _, _, _ = filter_run(stamps, gyro, cfg, AidingConfig(), accel=f)
    assert np.array_equal(q, q_ref) and list(st) == list(st_ref)


# -- simulated motions with exact truth ----------------------------------------------------

@pytest.mark.usefixtures('filter_path')
def test_tilt_from_gravity_under_pure_rotation():
    # tilted 25 deg and tumbling, no linear acceleration: started from the data the gravity
    # direction is exact, and stays so (the propagation is exact for these rates)
    R0 = Rotation.from_euler('ZYX', [40.0, 15.0, -20.0], degrees=True)
    stamps, gyro, f, _, Rt = simulate(60.0, omega=wobble, R0=R0)
    Re, _, _ = run(stamps, gyro, f, correction='gravity')
    assert incl_head_deg(Re, Rt)[0].max() < 1e-3
    # with a gyro bias of 0.3-0.36 deg/s the correction bounds the tilt error where the gyro
    # alone, started from the truth, drifts by more than 3 deg
    bias = np.array([0.3, -0.2, 0.1]) * D2R
    stamps, gyro, f, _, Rt = simulate(60.0, omega=wobble, R0=R0, bias=bias)
    Re, _, _ = run(stamps, gyro, f, correction='gravity')
    incl = incl_head_deg(Re, Rt)[0]
    assert incl.max() < 1.0 and incl[-1] < 0.4, (incl.max(), incl[-1])
    Rn, _, _ = run(stamps, gyro, f, correction='none', q0=tuple(np.roll(R0.as_quat(), 1)))
    assert incl_head_deg(Rn, Rt)[0][-1] > 3.0


@pytest.mark.usefixtures('filter_path')
def test_a_wrong_set_start_is_corrected():
    # the params set the start level while the body is tilted 25 deg: the filter starts from
    # the set attitude (it does not jump) and the specific force pulls it over
    R0 = Rotation.from_euler('ZYX', [40.0, 15.0, -20.0], degrees=True)
    stamps, gyro, f, _, Rt = simulate(60.0, omega=wobble, R0=R0)
    Re, _, _ = run(stamps, gyro, f, explicit=True, correction='gravity')
    incl = incl_head_deg(Re, Rt)[0]
    assert incl[0] > 24.0 and incl[-1] < 0.5, (incl[0], incl[-1])


@pytest.mark.usefixtures('filter_path')
def test_start_from_the_data_levels_and_finds_north():
    R0 = Rotation.from_euler('ZYX', [-70.0, 8.0, 12.0], degrees=True)
    stamps, gyro, f, m, Rt = simulate(20.0, R0=R0)
    Re, _, _ = run(stamps, gyro, f, m, correction='gravity_mag', magnetic_declination_deg=0.0)
    incl, head = incl_head_deg(Re, Rt)
    assert incl[0] < 1e-6 and head[-1] < 0.05, (incl[0], head[-1])


@pytest.mark.usefixtures('filter_path')
def test_declination_turns_the_heading():
    stamps, gyro, f, m, Rt = simulate(20.0)
    Re, _, _ = run(stamps, gyro, f, m, correction='gravity_mag', magnetic_declination_deg=10.0)
    yaw = Re[-1].as_euler('ZYX', degrees=True)[0]
    # the field points to magnetic north, 10 deg east of true north: the body faces magnetic
    # north, so its heading from true north is +10 deg
    assert yaw == pytest.approx(10.0, abs=0.05)


@pytest.mark.usefixtures('filter_path')
def test_a_bias_step_is_tracked_in_motion_and_at_rest():
    step = np.array([0.3, -0.2, 0.25]) * D2R

    def run_case(omega):
        stamps, gyro, f, m, Rt = simulate(240.0, omega=omega)
        gyro = gyro + np.where((stamps - stamps[0] > 60e9)[:, None], step, 0.0)
        cfg = IntegratorConfig(rate_model='average')
        flt = AttitudeFilter(cfg, AidingConfig(correction='gravity_mag'))
        for k in range(stamps.size):
            flt.add_mag(int(stamps[k]) - 1, m[k])
            flt.update(int(stamps[k]), gyro[k], f[k])
        return np.array(flt.gyro_bias)
    b = run_case(lambda t: (0.0, 0.0, 0.0))                 # at rest: every axis
    assert np.abs(b - step).max() < 0.01 * D2R, np.degrees(b - step)
    b = run_case(wobble)                  # moving: slower (bias_sigma_motion), horizontal axes
    assert np.abs(b[:2] - step[:2]).max() < 0.1 * D2R, np.degrees(b - step)


@pytest.mark.usefixtures('filter_path')
def test_a_lasting_acceleration_is_rejected_with_the_gate_and_counted():
    # 3 m/s^2 north for 1 s (a vehicle speeding up by 3 m/s), level and still otherwise
    stamps, gyro, f, _, Rt = simulate(30.0, accel_ned=lambda t: (3.0 if 10.0 <= t < 11.0 else 0.0, 0.0, 0.0))
    Re, _, c = run(stamps, gyro, f, correction='gravity', accel_rejection_deg=5.0)
    gated = incl_head_deg(Re, Rt)[0].max()
    Rd, _, c0 = run(stamps, gyro, f, correction='gravity')
    ungated = incl_head_deg(Rd, Rt)[0].max()
    assert gated < 0.1 and c['accel_rejected'] > 150, (gated, c)
    assert ungated > 1.0 and c0['accel_rejected'] == 0      # the default low-pass weighs it in: documented
    assert ungated < 5.0                                     # ... but bounded by the 3 s time constant


@pytest.mark.usefixtures('filter_path')
def test_a_tap_that_returns_is_used_and_not_counted():
    # a 30 m/s^2 tap for 20 ms and back (no lasting velocity): the gate lets it through
    def acc(t):
        return (30.0 if 10.0 <= t < 10.02 else -30.0 if 10.02 <= t < 10.04 else 0.0, 0.0, 0.0)
    stamps, gyro, f, _, Rt = simulate(20.0, accel_ned=acc)
    Re, _, c = run(stamps, gyro, f, correction='gravity', accel_rejection_deg=5.0)
    assert incl_head_deg(Re, Rt)[0].max() < 0.5 and c['accel_rejected'] == 0, c


@pytest.mark.usefixtures('filter_path')
def test_a_magnetic_disturbance_is_rejected():
    # iron nearby for 20 s: the field gains 40 uT sideways (norm and dip change)
    def dist(t):
        return M_NED + (np.array([0.0, 40e-6, 10e-6]) if 30.0 <= t < 50.0 else 0.0)
    stamps, gyro, f, m, Rt = simulate(70.0, omega=lambda t: (0.0, 0.0, 0.3 * math.sin(0.2 * t)), mag_ned=dist)
    Re, sd, c = run(stamps, gyro, f, m, correction='gravity_mag')
    head = incl_head_deg(Re, Rt)[1]
    assert head[stamps.size // 3:].max() < 0.5 and c['mag_rejected'] > 3000, (head.max(), c)
    Ro, _, _ = run(stamps, gyro, f, m, correction='gravity_mag', mag_rejection=False)
    assert incl_head_deg(Ro, Rt)[1].max() > 5.0              # taken in, it pulls the heading away


@pytest.mark.usefixtures('filter_path')
def test_magnetometer_order_late_stale_and_missing():
    stamps, gyro, f, m, Rt = simulate(15.0, omega=wobble)
    cfg = IntegratorConfig(rate_model='average')
    aid = AidingConfig(correction='gravity_mag')

    def go(schedule):
        flt = AttitudeFilter(cfg, aid)
        out, flt.deltas = [], []
        for k in range(stamps.size):
            for j in schedule(k, 'before'):
                flt.add_mag(int(stamps[j]), m[j])
            flt.update(int(stamps[k]), gyro[k], f[k])
            for j in schedule(k, 'after'):
                flt.add_mag(int(stamps[j]), m[j])
            out.append(flt.q_at_stamp)
            flt.deltas.append(flt.heading_offset)     # the heading offset after sample k
        return np.array(out), flt
    # sample k's field just before or just after the IMU sample of its stamp, or one IMU
    # sample late: each is levelled with the attitude of its own stamp, so the heading offsets
    # agree exactly; a field that comes before its IMU sample is in that sample's output, one
    # that comes after it in the next one's
    a, fa = go(lambda k, when: [k] if when == 'before' else [])
    b, fb = go(lambda k, when: [k] if when == 'after' else [])
    c, fc = go(lambda k, when: [k - 1] if when == 'before' and k else [])
    assert np.array_equal(b, c)
    da, db = np.array(fa.deltas), np.array(fb.deltas)
    assert np.array_equal(da[:-1], db[1:])
    assert fa.counts['mag_applied'] + fa.counts['mag_rejected'] == stamps.size
    assert fb.counts['mag_applied'] + fb.counts['mag_rejected'] == stamps.size - 1
    # stale: more than mag_max_age old when it comes
    d, fd = go(lambda k, when: [k - 200] if when == 'before' and k >= 200 else [])
    assert fd.counts['mag_stale'] > 0 and fd.counts['mag_applied'] == 0
    # out of order and invalid are counted, never applied
    flt = AttitudeFilter(cfg, aid)
    assert flt.add_mag(10, (1e-5, 0, 0)) == 'queued' and flt.add_mag(5, (1e-5, 0, 0)) == 'mag_out_of_order'
    assert flt.add_mag(20, (math.nan, 0, 0)) == 'mag_invalid' and flt.add_mag(30, (0, 0, 0)) == 'mag_invalid'
    # none at all: gravity only (the inclination is right, the heading stays where it began)
    e, fe = go(lambda k, when: [])
    incl, _ = incl_head_deg(Rotation.from_quat(e[:, [1, 2, 3, 0]]), Rt)
    assert not fe.mag_received and incl[-1] < 0.1 and fe.heading_stddev > fa.heading_stddev


@pytest.mark.usefixtures('filter_path')
def test_set_attitude_holds_and_the_corrections_continue_from_it():
    stamps, gyro, f, m, Rt = simulate(40.0, omega=wobble)
    flt = AttitudeFilter(IntegratorConfig(rate_model='average'), AidingConfig(correction='gravity'))
    for k in range(stamps.size // 2):
        flt.update(int(stamps[k]), gyro[k], f[k])
    q = Rotation.from_euler('ZYX', [10.0, 20.0, 0.0], degrees=True).as_quat()
    flt.set_attitude((q[3], q[0], q[1], q[2]))
    assert np.allclose(flt.q_at_stamp, (q[3], q[0], q[1], q[2]), atol=1e-15)
    for k in range(stamps.size // 2, stamps.size):
        flt.update(int(stamps[k]), gyro[k], f[k])
    incl, _ = incl_head_deg(Rotation.from_quat(np.roll(flt.q_at_stamp, -1)[None, :]), Rt[-1:])
    assert incl[0] < 2.0                          # pulled back towards the gravity direction


# -- real data -----------------------------------------------------------------------------

def vqf_online(imu, mag, meta):
    import vqf                          # requirements.txt (a test oracle, not a runtime dependency)
    ts = 1.0 / meta['timing']['sample_rate_hz']
    v = vqf.VQF(ts)
    out = v.updateBatch(np.ascontiguousarray(imu.rates), np.ascontiguousarray(imu.accel),
                        np.ascontiguousarray(mag.fields * 1e6))

    def to_r(q):
        return Rotation.from_quat(q[:, [1, 2, 3, 0]])
    return to_r(out['quat6D']), to_r(out['quat9D']), v


@pytest.fixture(scope='module', params=BROAD)
def broad(request):
    return (request.param,) + broad_trial(request.param)


@pytest.fixture(scope='module')
def broad_runs(broad):
    # the replay pipeline with the shipped defaults and correction as the only setting
    from frames_kin.paths import share_file
    from frames_kin.tools import pipeline
    name, imu, mag, truth, meta = broad
    frames = share_file('config', 'frames.yaml')
    out = {}
    for corr in ('gravity', 'gravity_mag'):
        res = pipeline.run(imu, {'correction': corr}, frames, mag=mag)
        # every sample goes out, but those held until the first field is used (gravity_mag)
        assert len(res.stamps) == len(imu.stamps) - res.counts.get('awaiting_heading', 0)
        assert res.counts.get('awaiting_heading', 0) <= (1 if corr == 'gravity_mag' else 0)
        R = R_ENU_NED * Rotation.from_quat(res.q_imu_world[:, [1, 2, 3, 0]])
        out[corr] = (res, broad_score(imu.stamps, R, truth, meta, res.index))
    q6, q9, _ = vqf_online(imu, mag, meta)
    out['vqf'] = (broad_score(imu.stamps, q6, truth, meta)[0], broad_score(imu.stamps, q9, truth, meta)[0])
    return out


#: gravity with VQF's own bias_sigma_motion (0.1 deg/s; ours is 0.05)
VQF_GRAVITY = AidingConfig(correction='gravity', bias_sigma_motion=0.1 * D2R)


@pytest.mark.usefixtures('filter_path')
def test_gravity_reproduces_vqf_with_its_integration():
    # with VQF's own propagation (exp, each sample the rate over the interval before it) and
    # its parameters, the gravity filter is VQF's 6D filter: the same inclination at every
    # sample, the same bias
    imu, mag, truth, meta = broad_trial(BROAD[0])
    q6, _, v = vqf_online(imu, mag, meta)
    cfg = IntegratorConfig(integrator='exp', rate_model='average')
    R_mount = R_FRD_IMU.as_quat()
    rates = R_FRD_IMU.apply(imu.rates)
    acc = R_FRD_IMU.apply(imu.accel)
    q, _, _, _, _ = filter_run(imu.stamps, rates, cfg, VQF_GRAVITY, accel=acc)
    R = R_ENU_NED * Rotation.from_quat(q[:, [1, 2, 3, 0]]) * Rotation.from_quat(R_mount)
    e = (R * q6.inv()).as_quat()                      # a constant heading offset, no tilt
    w, z = np.abs(e[:, 3]), e[:, 2]
    tilt = np.degrees(2 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0, 1)))
    assert tilt.max() < 2e-3, tilt.max()
    ours = broad_score(imu.stamps, R, truth, meta)[0][2]
    theirs = broad_score(imu.stamps, q6, truth, meta)[0][2]
    assert ours == pytest.approx(theirs, abs=1e-4)
    flt_b = AttitudeFilter(cfg, VQF_GRAVITY)
    for k in range(len(imu.stamps)):
        flt_b.update(int(imu.stamps[k]), rates[k], acc[k])
    bias_imu = R_FRD_IMU.inv().apply(flt_b.gyro_bias)
    assert np.abs(bias_imu - v.getBiasEstimate()[0]).max() < 1e-3 * D2R


def test_gravity_inclination_against_vqf_and_imu_tools_on_broad(broad, broad_runs):
    # targets: inclination RMS <= vqf online's (its defaults) and <= half of imu_tools' (ahrs
    # Madgwick at beta 0.1, imu_filter_madgwick's default gain, in its own NWU world)
    from ahrs.filters import Madgwick
    name, imu, _, truth, meta = broad
    incl = broad_runs['gravity'][1][0][2]
    vqf_incl = broad_runs['vqf'][0][2]
    assert incl <= vqf_incl, (name, incl, vqf_incl)
    q = Madgwick(gyr=imu.rates, acc=imu.accel, frequency=meta['timing']['sample_rate_hz'], gain=0.1).Q
    madgwick = broad_score(imu.stamps, Rotation.from_quat(q[:, [1, 2, 3, 0]]), truth, meta)[0][2]
    assert incl <= 0.5 * madgwick, (name, incl, madgwick)


def test_gravity_inclination_equals_vqf_at_the_same_bias_sigma_motion(broad, broad_runs):
    # the margin over vqf is the parameter, not a different filter (docs/aiding.md): vqf given
    # our bias_sigma_motion has our inclination to 1e-3 deg
    import vqf
    name, imu, mag, truth, meta = broad
    v = vqf.VQF(1.0 / meta['timing']['sample_rate_hz'], biasSigmaMotion=AidingConfig().bias_sigma_motion / D2R)
    q6 = v.updateBatch(np.ascontiguousarray(imu.rates), np.ascontiguousarray(imu.accel))['quat6D']
    theirs = broad_score(imu.stamps, Rotation.from_quat(q6[:, [1, 2, 3, 0]]), truth, meta)[0][2]
    assert broad_runs['gravity'][1][0][2] == pytest.approx(theirs, abs=1e-3), name


def test_gravity_mag_total_and_heading_beat_vqf_on_broad(broad, broad_runs):
    tot, head, _ = broad_runs['gravity_mag'][1][0]
    vt, vh, _ = broad_runs['vqf'][1]
    assert tot <= vt and head <= vh, (broad[0], (tot, head), (vt, vh))


@pytest.mark.parametrize('corr', ['gravity', 'gravity_mag'])
def test_published_covariance_is_honest_on_broad(broad, broad_runs, corr):
    # at least 90% of the per-axis inclination errors (world x and y) within 2 sigma of the
    # covariance imu/data publishes, and of the heading errors for gravity_mag
    res, (_, rv, ix) = broad_runs[corr]
    sd = res.stddev[ix]
    inside = np.mean(np.abs(rv[:, :2]) <= 2.0 * sd[:, [0]])
    assert inside >= 0.9, inside
    assert np.median(np.degrees(sd[:, 0])) < 1.5              # and not uselessly wide
    if corr == 'gravity_mag':
        assert np.mean(np.abs(rv[:, 2]) <= 2.0 * sd[:, 1]) >= 0.9


def test_replay_applies_the_correction_from_the_yaml(tmp_path, capsys):
    from rosbags.highlevel import AnyReader

    from frames_kin.tools import bagio
    from frames_kin.tools.replay import main
    require_data()
    bag = DATA / BROAD[1]
    params = tmp_path / 'params.yaml'
    params.write_text('/**:\n  ros__parameters:\n    correction: gravity_mag\n')
    out = tmp_path / 'out'
    rc = main([str(bag), '--params', str(params), '--truth-topic', '/ground_truth/pose', '--truth-frame', 'enu',
               '--output', str(out), '--quiet'])
    text = capsys.readouterr()
    assert rc == 0, text.err
    assert '(magnus6, average rates, correction gravity_mag)' in text.out and 'mag_applied' in text.out
    line = next(ln for ln in text.out.splitlines() if 'RMS inclination' in ln)
    assert float(line.split('RMS inclination ')[1].split()[0]) < 0.6, line
    # the gyro alone, with the same parameters and started from the truth, beside it
    rms = float(next(ln for ln in text.out.splitlines() if 'samples against truth' in ln).split('RMS ')[1].split()[0])
    line = next(ln for ln in text.out.splitlines() if 'gyro only (correction none' in ln)
    assert float(line.split('RMS ')[1].split()[0]) > 5.0 * rms, line
    # imu/data carries the filter's covariance: the same as the core's batch path
    imu, mag, truth, meta = broad_trial(BROAD[1])
    from frames_kin.paths import share_file
    from frames_kin.tools import pipeline
    res = pipeline.run(imu, {'correction': 'gravity_mag'}, share_file('config', 'frames.yaml'), mag=mag)
    with AnyReader([out], default_typestore=bagio.typestore()) as r:
        con = [c for c in r.connections if c.topic == '/imu/data']
        cov = np.array([r.deserialize(raw, c.msgtype).orientation_covariance
                        for c, _, raw in r.messages(connections=con)])
    np.testing.assert_allclose(cov[:, 0], res.stddev[:, 0] ** 2, rtol=1e-12)
    np.testing.assert_allclose(cov[:, 8], res.stddev[:, 1] ** 2, rtol=1e-12)
    # a magnetometer topic that is not there, or one given without gravity_mag: exit 2
    assert main([str(bag), '--params', str(params), '--truth-topic', '/ground_truth/pose',
                 '--mag-topic', '/nope', '--quiet']) == 2
    assert 'topic /nope is not in the bag' in capsys.readouterr().err
    assert main([str(bag), '--truth-topic', '/ground_truth/pose', '--mag-topic', '/imu/mag', '--quiet']) == 2
    assert '--mag-topic needs correction: gravity_mag' in capsys.readouterr().err


@pytest.mark.usefixtures('filter_path')
def test_a_slow_vehicle_takes_a_steady_field():
    # a vehicle that never turns faster than mag_new_min_rate (20 deg/s): its first reference
    # is the field that stays steady for 5 s (issue 32 item 3; VQF waits for 5 s of fast turns,
    # and the heading drifted with the z bias), with the default as with mag_new_min_rate 0
    stamps, gyro, f, m, Rt = simulate(50.0, omega=lambda t: (0.0, 0.0, 0.1 * math.sin(0.1 * t)),
                                      bias=(0.0, 0.0, 0.3 * D2R))
    Rd, _, c_default = run(stamps, gyro, f, m, correction='gravity_mag')
    Re, _, c = run(stamps, gyro, f, m, correction='gravity_mag', mag_new_min_rate=0.0)
    R0, _, _ = run(stamps, gyro, f, m, correction='gravity')
    for cc in (c_default, c):       # every field but the last (it comes after the last IMU sample)
        assert cc['mag_applied'] == stamps.size - 1 and cc['mag_rejected'] == 0, cc
    # the heading is then held to the field; without it the z bias turns it by 0.3 deg/s. (The
    # turns below 2 deg/s near each reversal pass for rest and disturb the bias on the way.)
    head, head_default, head_6d = (incl_head_deg(x, Rt)[1] for x in (Re, Rd, R0))
    assert np.array_equal(head, head_default)
    assert head.max() < 12.0 and head[-1] < 3.0 and head_6d[-1] > 15.0, (head.max(), head_6d[-1])


@pytest.mark.usefixtures('filter_path')
def test_a_hard_iron_offset_is_not_taken_for_wrong_axes():
    # a field in the right axes with a hard-iron offset of 30 % of its horizontal part wobbles
    # in azimuth as the body turns, but does not turn with it: never refused as wrong axes
    # (the same field in mixed-up axes is, within the first quarter turn after the first)
    stamps, gyro, f, m, Rt = simulate(24.0, omega=lambda t: (0.0, 0.0, 30 * D2R))
    h = 0.3 * math.hypot(M_NED[0], M_NED[1]) * np.array([0.6, 0.8, 0.0])
    _, _, c = run(stamps, gyro, f, m + h, correction='gravity_mag')
    # (its norm, which varies with the heading, has some of them rejected as a disturbance)
    assert c['mag_wrong_axes'] == 0 and c['mag_applied'] > 0.5 * stamps.size, c
    _, _, c = run(stamps, gyro, f, m * np.array([1.0, -1.0, -1.0]), correction='gravity_mag')
    assert c['mag_wrong_axes'] > 0.75 * stamps.size, c
