# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The offline (acausal) estimate (core/attitude/offline.py, frames-kin-replay --offline).

Oracles: the exact truth of simulated motions (support.aiding.simulate, with a drifting gyro
bias, white noise on every sensor and linear accelerations), the analytic uncertainty of a
bias at rest, `vqf.offlineVQF` (its defaults) on the same samples, and the shared BROAD trials
scored with BROAD's own metrics (support.aiding.broad_score, scipy)."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.core.attitude.offline import offline_run, OfflineOptions
from frames_kin.core.errors import ConfigError, InvalidInputError
from support.aiding import BROAD, broad_score, broad_trial, G, incl_head_deg, R_ENU_NED, simulate, wobble
from support.env import require_data

HZ = 200.0
SG, SA, SM = 0.004, 0.05, 0.3e-6           # white noise per sample: gyro rad/s, accel m/s^2, field T
B0 = np.array([0.01, -0.015, 0.008])       # rad/s
CFG = IntegratorConfig(rate_model='average')          # exact for simulate's rates


def trial(seed, seconds=180.0, rest=10.0, acc_amp=0.3, drift=0.003):
    """(stamps, gyro, f, m, R_true, bias): at rest for ``rest`` s, then a slow tumble with linear
    accelerations of ``acc_amp`` m/s^2 that come back (bounded velocity); bias B0 plus a sine
    of ``drift`` rad/s and period 120 s per axis; white noise SG, SA, SM."""
    rng = np.random.default_rng(seed)
    ph = rng.uniform(0.0, 2.0 * math.pi, 6)

    def omega(t):
        return wobble(t) if t >= rest else (0.0, 0.0, 0.0)

    def accel(t):
        if t < rest:
            return (0.0, 0.0, 0.0)
        return (acc_amp * math.sin(1.1 * t + ph[0]), acc_amp * math.sin(0.7 * t + ph[1]),
                0.5 * acc_amp * math.sin(1.9 * t + ph[2]))
    st, g, f, m, Rt = simulate(seconds, HZ, omega=omega, accel_ned=accel)
    t = (st - st[0]) * 1e-9
    b = B0 + drift * np.sin(2.0 * math.pi * t[:, None] / 120.0 + ph[3:])
    return (st, g + b + SG * rng.normal(size=g.shape), f + SA * rng.normal(size=f.shape),
            m + SM * rng.normal(size=m.shape), Rt, b)


def _rot(q):
    return Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]])


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def _errors(q, Rt):
    """(inclination RMS, total RMS) in degrees against the truth."""
    R = _rot(q)
    return _rms(incl_head_deg(R, Rt)[0]), _rms(np.degrees((R * Rt.inv()).magnitude()))


def _vqf_offline(gyr, acc, mag_ut, ts):
    import vqf                          # requirements.txt (a test oracle, not a runtime dependency)
    v = vqf.offlineVQF(*(np.ascontiguousarray(x, dtype=float) for x in (gyr, acc, mag_ut)), ts)
    return _rot(v['quat6D']), _rot(v['quat9D'])


@pytest.fixture(scope='module')
def sims():
    """Per seed: {(estimator, '6D' | '9D'): (inclination RMS, total RMS)} and the bias error."""
    out = []
    for seed in range(3):
        st, g, f, m, Rt, b = trial(seed)
        res = {}
        for corr, key in (('gravity', '6D'), ('gravity_mag', '9D')):
            a = AidingConfig(correction=corr)
            kw = {'mag_stamps': st, 'mag_fields': m} if corr == 'gravity_mag' else {}
            res['online', key] = _errors(filter_run(st, g, CFG, a, accel=f, **kw)[0], Rt)
            q, status, w, sd, counts, bias = offline_run(st, g, CFG, a, f, **kw)
            res['offline', key] = _errors(q, Rt)
            assert np.isin(status, ('accepted', 'awaiting_heading')).all() and sd.shape == (len(st), 2)
        # vqf in our frd body axes: its world is ENU with y towards magnetic north
        r6, r9 = _vqf_offline(g, f, m * 1e6, 1.0 / HZ)
        truth_enu = R_ENU_NED * Rt
        res['vqf', '6D'] = (_rms(incl_head_deg(r6, truth_enu)[0]), None)
        res['vqf', '9D'] = (None, _rms(np.degrees((r9 * truth_enu.inv()).magnitude())))
        out.append(res)
    return out


# -- settings and inputs --------------------------------------------------------------------

def test_bad_settings_and_inputs_are_refused():
    st, g, f, m, _, _ = trial(0, seconds=2.0, rest=1.0)
    for bad in ({'heading_smoothing': -1.0}, {'incl_smoothing': math.inf}, {'bias_smoothing': True}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            OfflineOptions(**bad)
    with pytest.raises(ConfigError, match="needs correction 'gravity' or 'gravity_mag'"):
        offline_run(st, g, CFG, AidingConfig(), f)
    with pytest.raises(ConfigError, match='earth_rate'):
        offline_run(st, g, IntegratorConfig(earth_rate=True, latitude_deg=45.0), AidingConfig(correction='gravity'), f)
    with pytest.raises(InvalidInputError, match='accel'):
        offline_run(st, g, CFG, AidingConfig(correction='gravity'), None)


# -- simulated truth ------------------------------------------------------------------------

@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('key', ['6D', '9D'])
def test_offline_beats_the_online_filter_on_simulated_trials(sims, seed, key):
    # the target: at least 10% better than our own online filter on the same samples
    # (6D: the inclination, heading being unobservable; 9D: the whole attitude)
    i = 0 if key == '6D' else 1
    on, off = sims[seed]['online', key][i], sims[seed]['offline', key][i]
    assert off <= 0.9 * on, (seed, key, off, on)


def test_a_constant_bias_at_rest_is_recovered_to_its_analytic_uncertainty():
    # still for 60 s: the best any estimator can do is the mean of the gyro over the whole
    # recording, sigma / sqrt(N) per axis; the offline bias is within 3x of that (RMS over the
    # samples), the causal filter's (which has seen only the past) is far outside
    for seed in range(3):
        st, g, f, m, Rt, _ = trial(seed, seconds=60.0, rest=100.0, drift=0.0)
        a = AidingConfig(correction='gravity_mag')
        q, _, _, _, _, bias = offline_run(st, g, CFG, a, f, mag_stamps=st, mag_fields=m)
        sigma_mean = SG / math.sqrt(len(st))
        e = bias - B0
        assert _rms(e) <= 3.0 * sigma_mean, (seed, _rms(e), sigma_mean)
        w_on = filter_run(st, g, CFG, a, accel=f, mag_stamps=st, mag_fields=m)[2]
        assert _rms(g - w_on - B0) > 10.0 * sigma_mean
        # the inclination within 3x of the noise's own budget: the accelerometer's noise averaged
        # over the kernel (1-sigma incl_smoothing: 2 sqrt(pi) sigma samples in effect) and the
        # gyro's angle random walk over the same time
        s = OfflineOptions().incl_smoothing
        budget = math.hypot(SA / G / math.sqrt(2.0 * math.sqrt(math.pi) * s * HZ), SG * math.sqrt(s / HZ))
        incl = _rms(np.radians(incl_head_deg(_rot(q), Rt)[0]))
        assert incl <= 3.0 * budget, (seed, math.degrees(incl), math.degrees(budget))


def test_a_time_jump_splits_the_recording_and_both_parts_are_estimated():
    st, g, f, m, Rt, _ = trial(1, seconds=60.0)
    st = st.copy()
    st[len(st) // 2:] += 5_000_000_000            # a 5 s gap (> max_dt): the filter starts again there
    a = AidingConfig(correction='gravity_mag')
    q_on, s_on = filter_run(st, g, CFG, a, accel=f, mag_stamps=st, mag_fields=m)[:2]
    q, status = offline_run(st, g, CFG, a, f, mag_stamps=st, mag_fields=m)[:2]
    assert list(status) == list(s_on) and list(status).count('gap_restart') == 1
    for part in (slice(1000, len(st) // 2), slice(len(st) // 2 + 2000, None)):
        on, off = _errors(q_on[part], Rt[part])[1], _errors(q[part], Rt[part])[1]
        assert off < on, (part, off, on)


# -- against vqf's offline mode and on the shared BROAD trials -------------------------------

@pytest.fixture(scope='module')
def broads():
    """Per BROAD trial: BROAD's (total, heading, inclination) RMS of ours online and offline
    through the replay pipeline, and of vqf.offlineVQF, over the movement samples with truth."""
    require_data()
    from frames_kin.paths import share_file
    from frames_kin.tools import pipeline
    frames = share_file('config', 'frames.yaml')
    out = {}
    for name in BROAD:
        imu, mag, truth, meta = broad_trial(name)
        res = {}
        for corr in ('gravity', 'gravity_mag'):
            for mode in ('online', 'offline'):
                r = pipeline.run(imu, {'correction': corr}, frames, mag=mag, offline=mode == 'offline')
                R = R_ENU_NED * _rot(r.q_imu_world)
                res[mode, corr] = broad_score(imu.stamps, R, truth, meta, r.index)[0]
        r6, r9 = _vqf_offline(imu.rates, imu.accel, mag.fields * 1e6, 1.0 / meta['timing']['sample_rate_hz'])
        res['vqf', 'gravity'] = broad_score(imu.stamps, r6, truth, meta)[0]
        res['vqf', 'gravity_mag'] = broad_score(imu.stamps, r9, truth, meta)[0]
        out[name] = res
    return out


@pytest.mark.parametrize('name', BROAD)
def test_broad_offline_is_at_least_10_percent_better_than_online(broads, name):
    r = broads[name]
    assert r['offline', 'gravity'][2] <= 0.9 * r['online', 'gravity'][2], r
    assert r['offline', 'gravity_mag'][0] <= 0.9 * r['online', 'gravity_mag'][0], r
    assert r['offline', 'gravity_mag'][1] <= 0.9 * r['online', 'gravity_mag'][1], r


@pytest.mark.parametrize('name', BROAD)
def test_broad_9d_total_and_heading_ahead_of_vqf_offline(broads, name):
    ours, theirs = broads[name]['offline', 'gravity_mag'], broads[name]['vqf', 'gravity_mag']
    assert ours[0] < theirs[0] and ours[1] < theirs[1], (name, ours, theirs)


def test_ahead_of_vqf_offline_on_the_6d_and_9d_means(broads, sims):
    # the target: the means over the BROAD trials and our simulated ones (6D: the
    # inclination; 9D: the total). Per trial, ours 6D is not ahead everywhere: broad_02's
    # inclination is 0.318 deg against vqf's 0.312 (docs/benchmarks.md)
    ours6 = [broads[n]['offline', 'gravity'][2] for n in BROAD] + [s['offline', '6D'][0] for s in sims]
    vqf6 = [broads[n]['vqf', 'gravity'][2] for n in BROAD] + [s['vqf', '6D'][0] for s in sims]
    ours9 = [broads[n]['offline', 'gravity_mag'][0] for n in BROAD] + [s['offline', '9D'][1] for s in sims]
    vqf9 = [broads[n]['vqf', 'gravity_mag'][0] for n in BROAD] + [s['vqf', '9D'][1] for s in sims]
    assert np.mean(ours6) < np.mean(vqf6), (ours6, vqf6)
    assert np.mean(ours9) < np.mean(vqf9), (ours9, vqf9)


# -- the replay and a regression suite -------------------------------------------------------

@pytest.fixture(scope='module')
def sim_bag(tmp_path_factory):
    from frames_kin.tools.simulate import main as simulate_bag
    d = tmp_path_factory.mktemp('offline')
    bag = d / 'tumbling'
    assert simulate_bag(['tumbling', '-o', str(bag), '--duration', '40', '--rate', '100', '--rest', '5',
                         '--gyro-noise', '0.003', '--gyro-bias', '0.01,-0.008,0.012', '--seed', '3']) == 0
    (d / 'gm.yaml').write_text('/**:\n  ros__parameters:\n    correction: gravity_mag\n')
    return d, bag


def _rms_line(text):
    line = next(ln for ln in text.splitlines() if 'samples against truth' in ln)
    return float(line.split('RMS ')[1].split()[0]), line


def test_replay_offline_end_to_end(sim_bag, capsys):
    from rosbags.highlevel import AnyReader

    from frames_kin.tools import bagio
    from frames_kin.tools.replay import main
    d, bag = sim_bag
    figures, topics = {}, {}
    for mode in ('online', 'offline'):
        out = d / f'out_{mode}'
        argv = [str(bag), '--params', str(d / 'gm.yaml'), '--truth-topic', '/ground_truth/pose',
                '--output', str(out), '--quiet'] + (['--offline'] if mode == 'offline' else [])
        assert main(argv) == 0
        text = capsys.readouterr().out
        assert ('OFFLINE: acausal' in text) == (mode == 'offline'), text
        assert ('(offline estimate, acausal)' in text) == (mode == 'offline'), text
        figures[mode] = _rms_line(text)[0]
        with AnyReader([out], default_typestore=bagio.typestore()) as r:
            topics[mode] = {c.topic: c.msgcount for c in r.connections}
    assert topics['offline'] == topics['online']           # the same topics, as many messages
    assert figures['offline'] <= 0.9 * figures['online'], figures
    # no correction: nothing to smooth, exit 2 and nothing written
    assert main([str(bag), '--offline', '--output', str(d / 'none'), '--quiet']) == 2
    assert "offline: needs correction 'gravity' or 'gravity_mag'" in capsys.readouterr().err
    assert not (d / 'none').exists()


def test_a_suite_case_takes_offline(sim_bag, tmp_path):
    import json

    from frames_kin.tools.regress import main as regress
    d, bag = sim_bag
    suite = tmp_path / 'suite.yaml'
    case = f"bag: {bag}, params: {d / 'gm.yaml'}, truth_topic: /ground_truth/pose"
    suite.write_text('cases:\n'
                     f'  - {{name: online, {case}, tolerance_deg: 10.0}}\n'
                     f'  - {{name: offline, {case}, offline: true, tolerance_deg: 10.0}}\n'
                     f'  - {{name: offline_none, bag: {bag}, truth_topic: /ground_truth/pose, offline: true}}\n')
    js = tmp_path / 'r.json'
    assert regress([str(suite), '--json', str(js), '--quiet']) == 1        # offline_none: an error
    res = {c['name']: c for c in json.loads(js.read_text())['cases']}
    assert res['online']['status'] == res['offline']['status'] == 'passed', res
    assert res['offline']['figures']['rms_deg'] <= 0.9 * res['online']['figures']['rms_deg'], res
    assert res['offline_none']['status'] == 'error' and 'needs correction' in res['offline_none']['message']
