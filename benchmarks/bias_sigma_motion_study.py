# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Why ``bias_sigma_motion`` defaults to 0.05 deg/s and not VQF's 0.1 (docs/aiding.md).

Part 1, real data: inclination RMS of ``correction: gravity`` (and total / heading of
``gravity_mag`` on BROAD) over a range of values on every shared recording, and vqf online at
its default and at ours. Part 2, simulated trials by motion class (slow and fast rotation,
translation, tapping, vibration; gyro noise, a start bias and a random-walk drift), so the
choice is also seen where the two BROAD trials say nothing. Run:
``python benchmarks/bias_sigma_motion_study.py`` (about 2 minutes; part 1 needs ../shared/data/real).
"""
import math

import numpy as np
from scipy.spatial.transform import Rotation

from frames_kin.core.attitude.aiding import AidingConfig
from frames_kin.core.attitude.batch import filter_run
from frames_kin.core.attitude.integrator import IntegratorConfig
from frames_kin.paths import share_file
from frames_kin.tools import bagio, pipeline
from support.aiding import BROAD, broad_score, broad_trial, D2R, incl_head_deg, R_ENU_NED, simulate
from support.env import DATA

VALUES_DEG = (0.1, 0.08, 0.07, 0.06, 0.05, 0.04, 0.03, 0.02)


def _r(q):
    return Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]])


def real_data():
    """Print the sweep on the shared recordings."""
    import vqf
    frames = share_file('config', 'frames.yaml')
    for name in BROAD:
        imu, mag, truth, meta = broad_trial(name)
        print(name)
        for s in VALUES_DEG:
            p = {'bias_sigma_motion': s * D2R}
            g = pipeline.run(imu, {'correction': 'gravity', **p}, frames, mag=mag)
            gm = pipeline.run(imu, {'correction': 'gravity_mag', **p}, frames, mag=mag)
            inc = broad_score(imu.stamps, R_ENU_NED * _r(g.q_imu_world), truth, meta, g.index)[0][2]
            tot, head, _ = broad_score(imu.stamps, R_ENU_NED * _r(gm.q_imu_world), truth, meta, gm.index)[0]
            print(f'  frames_kin {s:.2f} deg/s: inclination {inc:.4f}, total {tot:.4f}, heading {head:.4f}')
        for s in (0.1, 0.05):
            v = vqf.VQF(1.0 / meta['timing']['sample_rate_hz'], biasSigmaMotion=s).updateBatch(
                np.ascontiguousarray(imu.rates), np.ascontiguousarray(imu.accel),
                np.ascontiguousarray(mag.fields * 1e6))
            inc = broad_score(imu.stamps, _r(v['quat6D']), truth, meta)[0][2]
            tot, head, _ = broad_score(imu.stamps, _r(v['quat9D']), truth, meta)[0]
            print(f'  vqf online {s:.2f} deg/s: inclination {inc:.4f}, total {tot:.4f}, heading {head:.4f}')
    # RepoIMU: another sensor at 100 Hz; its world is z up, so the inclination is comparable
    with bagio.open_reader(DATA / 'repoimu_tstick') as r:
        raw = bagio.read_raw(r, {'/imu/data_raw': (bagio.IMU,), '/ground_truth/pose': (bagio.POSE,)})
        imu = bagio.read_imu(r, '/imu/data_raw', raws=raw['/imu/data_raw'][1])
        truth = bagio.read_orientations(r, '/ground_truth/pose', *raw['/ground_truth/pose'][::-1])
    _, ia, ib = np.intersect1d(imu.stamps, truth[0], return_indices=True)
    keep = imu.stamps[ia] > imu.stamps[0] + 3.5e9                # after its rest
    print('repoimu_tstick (gravity)')
    for s in VALUES_DEG:
        g = pipeline.run(imu, {'correction': 'gravity', 'bias_sigma_motion': s * D2R}, frames)
        inc, _ = incl_head_deg((R_ENU_NED * _r(g.q_imu_world))[ia[keep]], _r(truth[1][ib[keep]]))
        print(f'  frames_kin {s:.2f} deg/s: inclination {math.sqrt(np.mean(inc ** 2)):.4f}')


def _sines(rng, amp, fmin, fmax, k=4):
    f, ph, a = rng.uniform(fmin, fmax, (3, k)), rng.uniform(0, 2 * math.pi, (3, k)), rng.uniform(0.3, 1, (3, k))
    a = a / a.sum(axis=1, keepdims=True) * amp
    return lambda t: tuple(float((a[i] * np.sin(2 * math.pi * f[i] * t + ph[i])).sum()) for i in range(3))


def _motion(kind, rng):
    if kind == 'slow rotation':
        return _sines(rng, 60 * D2R, 0.05, 0.3), None
    if kind == 'fast rotation':
        return _sines(rng, 300 * D2R, 0.2, 1.5), None
    if kind == 'translation':             # zero-mean accelerations up to 0.4 pi^2 = 3.9 m/s^2, 0.2-0.8 Hz
        p = _sines(rng, 0.4, 0.2, 0.8)
        return _sines(rng, 20 * D2R, 0.05, 0.3), lambda t: tuple(-(math.pi ** 2) * x for x in p(t))
    if kind == 'tapping':                 # one-sided pulses: 30 m/s^2 (x, every 1 s), 15 m/s^2 (z, 1.3 s), 10 ms
        return _sines(rng, 30 * D2R, 0.05, 0.3), lambda t: (30.0 * (t % 1.0 < 0.01), 0.0,
                                                            15.0 * ((t + 0.5) % 1.3 < 0.01))
    w0 = _sines(rng, 40 * D2R, 0.05, 0.3)                         # vibration at 9-17 Hz
    return (lambda t: tuple(x + 3 * D2R * math.sin(2 * math.pi * 12 * t + i) for i, x in enumerate(w0(t))),
            lambda t: (2.0 * math.sin(2 * math.pi * 12 * t), 2.0 * math.cos(2 * math.pi * 17 * t),
                       1.5 * math.sin(2 * math.pi * 9 * t)))


def simulated(drift_deg_s=0.0005, seeds=4, hz=285.714, rest=20.0, seconds=140.0):
    """Print the inclination RMS (deg, after rest + 5 s) per motion class and seed."""
    print(f'simulated, {hz} Hz, gyro noise 0.3 deg/s, bias 0.3 deg/s sigma, drift '
          f'{drift_deg_s} deg/s per sample (random walk)')
    for kind in ('slow rotation', 'fast rotation', 'translation', 'tapping', 'vibration'):
        res = {s: [] for s in (0.1, 0.05)}
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            w, acc = _motion(kind, rng)
            stamps, gyro, f, _, Rt = simulate(
                seconds, hz, omega=lambda t: (0.0, 0.0, 0.0) if t < rest else w(t - rest),
                accel_ned=None if acc is None else (lambda t: (0.0, 0.0, 0.0) if t < rest else acc(t - rest)))
            n = stamps.size
            gyro = (gyro + rng.normal(0, 0.3 * D2R, 3) + np.cumsum(rng.normal(0, drift_deg_s * D2R, (n, 3)), axis=0)
                    + rng.normal(0, 0.3 * D2R, (n, 3)))
            f = f + rng.normal(0, 0.03, (n, 3))
            k0 = int((rest + 5.0) * hz)
            for s in res:
                q = filter_run(stamps, gyro, IntegratorConfig(rate_model='average'),
                               AidingConfig(correction='gravity', bias_sigma_motion=s * D2R), accel=f)[0]
                inc, _ = incl_head_deg(_r(q)[k0:], Rt[k0:])
                res[s].append(math.sqrt(np.mean(inc ** 2)))
        print(f'  {kind}: ' + '; '.join(f'{s} deg/s ' + ' '.join(f'{x:.3f}' for x in v) for s, v in res.items()))


if __name__ == '__main__':
    if DATA.exists():
        real_data()
    simulated()
    simulated(drift_deg_s=0.0)
