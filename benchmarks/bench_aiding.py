# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 15: gravity and magnetometer aiding on the shared BROAD trials, side by side with vqf,
imufusion and ahrs (Madgwick, Mahony; Madgwick at beta 0.1 stands for imu_tools' node), with
BROAD's metrics; and the cost per sample against correction none. Issue 29: the offline
(acausal) estimate against vqf's offline mode and our online filter, same runs."""
import math
import pathlib
import time

import numpy as np
from scipy.spatial.transform import Rotation

from common import per_run, Table
from support.aiding import BROAD, broad_trial, movement_rows, R_ENU_NED

HERE = pathlib.Path(__file__).resolve().parent
R_ENU_NWU = Rotation.from_euler('z', 90.0, degrees=True)      # ahrs' Madgwick works in NWU


def error_split(stamps, R_imu_enu, truth):
    """The samples of ``stamps`` with truth, and BROAD's total, heading and inclination error
    (rad) at each: e = est * truth^-1, heading about the world's vertical."""
    _, ia, ib = np.intersect1d(stamps, truth[0], return_indices=True)
    e = (R_imu_enu[ia] * Rotation.from_quat(truth[1][ib][:, [1, 2, 3, 0]]).inv()).as_quat()
    w, z = np.abs(e[:, 3]), e[:, 2]
    return (ia, 2 * np.arccos(np.clip(w, 0, 1)), 2 * np.arctan2(np.abs(z), w),
            2 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0, 1)))


def score(stamps, R_imu_enu, truth, meta, index=None):
    """BROAD's RMS (deg) over the movement samples with truth: total, heading, inclination.
    ``stamps``: the input's; ``index``: the input sample of each row (support.aiding.movement_rows)."""
    rows, idx = movement_rows(meta, index, len(stamps))
    _, *errs = error_split(stamps[idx], R_imu_enu[rows], truth)
    return tuple(float(np.degrees(np.sqrt(np.mean(x ** 2)))) for x in errs)


def over_time(stamps, R_imu_enu, truth):
    """(t_s, total_deg, inclination_deg) at every sample with truth (t from the first)."""
    ia, tot, _, inc = error_split(stamps, R_imu_enu, truth)
    return (stamps[ia] - stamps[0]) * 1e-9, np.degrees(tot), np.degrees(inc)


def at_times(t, err, t0, at=(10.0, 30.0, 60.0)):
    """The error at the truth sample nearest to t0 + each of ``at`` (s)."""
    return [float(err[int(np.argmin(np.abs(t - (t0 + a))))]) for a in at]


def plot_over_time(path, name, curves, t0):
    """Inclination (6D) and total (9D) error of every estimator against time, one PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for label, (t, tot, inc), ax in curves:
        e = tot if ax else inc
        k = max(int(round(1.0 / np.median(np.diff(t)))), 1)           # about 1 s of samples
        step = k // 10 or 1                                            # 10 points a second
        mean = np.convolve(e, np.ones(k) / k, mode='valid')[::step]
        ours = label.startswith('frames_kin')
        axes[ax].plot(t[k - 1:][::step], mean, lw=2.0 if ours else 0.9, zorder=3 if ours else 2,
                      color='black' if ours else None, label=label)
    for ax, what in zip(axes, ('inclination error, 6D (gravity) [deg]', 'total error, 9D (gravity_mag) [deg]')):
        ax.axvline(t0, color='0.5', ls=':')
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
        ax.legend(loc='upper left', fontsize=8)
    axes[1].set_xlabel('time [s] (dotted: motion starts); each curve is the error averaged over 1 s')
    axes[0].set_title(f'{name}: every estimator, defaults')
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _wxyz(q):
    return Rotation.from_quat(np.asarray(q)[:, [1, 2, 3, 0]])


def peers(imu, mag, meta):
    """{name: (R 9D or None, R 6D)} of every peer, imu_link in ENU."""
    import imufusion
    import vqf
    from ahrs.filters import Madgwick, Mahony
    hz = meta['timing']['sample_rate_hz']
    gyr, acc, m_ut = (np.ascontiguousarray(x) for x in (imu.rates, imu.accel, mag.fields * 1e6))
    out = {}
    v = vqf.VQF(1.0 / hz).updateBatch(gyr, acc, m_ut)
    out['vqf 2.1.2 online'] = (_wxyz(v['quat9D']), _wxyz(v['quat6D']))
    v = vqf.offlineVQF(gyr, acc, m_ut, 1.0 / hz)
    out['vqf offline (acausal)'] = (_wxyz(v['quat9D']), _wxyz(v['quat6D']))
    s = imufusion.AhrsSettings()
    s.convention = imufusion.CONVENTION_ENU      # the keyword is ignored in 1.3.3: the property works
    s.sample_rate = int(round(hz))
    q9, q6 = np.empty((len(gyr), 4)), np.empty((len(gyr), 4))
    a9, a6 = imufusion.Ahrs(), imufusion.Ahrs()
    a9.set_settings(s)
    a6.set_settings(s)
    g_deg, acc_g = np.degrees(gyr), acc / 9.81
    for k in range(len(gyr)):
        a9.update(g_deg[k], acc_g[k], m_ut[k])
        a6.update_no_magnetometer(g_deg[k], acc_g[k])
        q9[k], q6[k] = a9.get_quaternion(), a6.get_quaternion()
    out['imufusion 1.3.3 defaults'] = (_wxyz(q9), _wxyz(q6))
    out['ahrs Madgwick defaults'] = (R_ENU_NWU * _wxyz(Madgwick(gyr=gyr, acc=acc, mag=m_ut, frequency=hz).Q),
                                     _wxyz(Madgwick(gyr=gyr, acc=acc, frequency=hz).Q))
    out['imu_tools (ahrs Madgwick beta 0.1)'] = (
        R_ENU_NWU * _wxyz(Madgwick(gyr=gyr, acc=acc, mag=m_ut, frequency=hz, gain=0.1).Q),
        _wxyz(Madgwick(gyr=gyr, acc=acc, frequency=hz, gain=0.1).Q))
    out['ahrs Mahony defaults'] = (_wxyz(Mahony(gyr=gyr, acc=acc, mag=m_ut, frequency=hz).Q),
                                   _wxyz(Mahony(gyr=gyr, acc=acc, frequency=hz).Q))
    return out


def run():
    """Return the tables."""
    from frames_kin.core.attitude.aiding import AidingConfig
    from frames_kin.core.attitude.batch import filter_run, propagate
    from frames_kin.paths import share_file
    from frames_kin.ros.params import integrator_config
    from frames_kin.tools import pipeline
    acc_t = Table('Aiding on the BROAD trials (issue 15)',
                  "BROAD's metrics (total, heading, inclination RMS in degrees over the movement samples with truth; "
                  'imu_link in ENU against the truth). frames_kin with the shipped defaults and `correction` as the '
                  'only setting, through the replay pipeline; every peer with its defaults, in the same run. Ratios '
                  'are ours / peer. The imu_tools node equals ahrs Madgwick at beta 0.1 within 0.1 deg.')
    cost_t = Table('Aiding cost per sample (issue 15)',
                   'Seconds per IMU sample over a whole BROAD trial (53 240 samples), best of 3, measured in turn: the '
                   'batch path of the replay (core.attitude.batch.filter_run, whose loop is compiled: core/_filter.c) '
                   "against correction none's (core.attitude.batch.propagate). Target: correction on <= 2x "
                   'correction none.')
    time_t = Table('Aiding error over time (issue 15)',
                   'Error (deg) at 10, 30 and 60 s after the motion starts, and RMS over the whole trial (every '
                   'sample with truth): inclination for the 6D estimators (frames_kin gravity), total for the 9D ones '
                   '(frames_kin gravity_mag); the same runs as above. Plotted for every estimator: '
                   '[broad_02](figures/aiding_broad_02.png), [broad_11](figures/aiding_broad_11.png).')
    off_t = Table('Offline estimate (issue 29)',
                  "frames-kin-replay --offline (core.attitude.offline) on the BROAD trials, BROAD's metrics as above "
                  '(RMS deg over the movement samples with truth), through the replay pipeline with the shipped '
                  'defaults and `correction` as the only setting; against vqf.offlineVQF with its defaults and our '
                  'online filter, in the same run. Targets: ahead of vqf offline (ratio < 1) and at least 10% better '
                  'than online (<= 0.9x). Speed: samples per second of the whole offline estimate (both passes, '
                  'the re-integration, the smoothing) on the core arrays of broad_02, gravity_mag, best of 3 (vqf '
                  'offline likewise).')
    figures = HERE.parent / 'docs' / 'figures'
    figures.mkdir(exist_ok=True)
    frames = share_file('config', 'frames.yaml')
    for name in BROAD:
        imu, mag, truth, meta = broad_trial(name)
        short = name[:8]
        ours = {}
        curves = []
        for corr in ('gravity', 'gravity_mag'):
            res = pipeline.run(imu, {'correction': corr}, frames, mag=mag)
            R = R_ENU_NED * _wxyz(res.q_imu_world)
            ours[corr] = score(imu.stamps, R, truth, meta, res.index)
            curves.append((f'frames_kin {corr}', over_time(res.stamps, R, truth), int(corr == 'gravity_mag')))
        offline = {}
        for corr in ('gravity', 'gravity_mag'):
            res = pipeline.run(imu, {'correction': corr}, frames, mag=mag, offline=True)
            offline[corr] = score(imu.stamps, R_ENU_NED * _wxyz(res.q_imu_world), truth, meta, res.index)
        rotations = peers(imu, mag, meta)
        figs = {k: (score(imu.stamps, r9, truth, meta), score(imu.stamps, r6, truth, meta))
                for k, (r9, r6) in rotations.items()}
        t_move = (imu.stamps[meta['movement_segments_index'][0][0]] - imu.stamps[0]) * 1e-9
        for k, (r9, r6) in rotations.items():
            curves.append((k, over_time(imu.stamps, r6, truth), 0))
            curves.append((k, over_time(imu.stamps, r9, truth), 1))
        plot_over_time(figures / f'aiding_{short}.png', name, curves, t_move)
        mine = {ax: c for label, c, ax in curves if label.startswith('frames_kin')}
        for ax, kind in ((0, 'inclination'), (1, 'total')):
            t, tot, inc = mine[ax]
            e = tot if ax else inc
            a = at_times(t, e, t_move)
            rms = math.sqrt(np.mean(e ** 2))
            for label, (tp, totp, incp), axp in curves:
                if axp != ax or label.startswith('frames_kin'):
                    continue
                ep = totp if ax else incp
                b = at_times(tp, ep, t_move)
                rp = math.sqrt(np.mean(ep ** 2))
                ours_txt = ' / '.join(f'{x:.2f}' for x in a) + f'; {rms:.3f}'
                time_t.add(f'{short} {kind}: +10 / +30 / +60 s; RMS', ours_txt,
                           f'{label}: ' + ' / '.join(f'{x:.2f}' for x in b) + f'; {rp:.3f}', f'{rms / rp:.2f}x RMS',
                           '-', None)
        vqf9, vqf6 = figs['vqf 2.1.2 online']
        it6 = figs['imu_tools (ahrs Madgwick beta 0.1)'][1]
        g, gm = ours['gravity'][2], ours['gravity_mag']
        acc_t.add(f'{short} gravity: inclination', f'{g:.4f}', f'vqf online 6D {vqf6[2]:.4f}',
                  f'{g / vqf6[2]:.4f}x', '<= 1.0x', g <= vqf6[2])
        acc_t.add(f'{short} gravity: inclination', f'{g:.4f}', f'imu_tools 6D {it6[2]:.4f}',
                  f'{g / it6[2]:.3f}x', '<= 0.5x', g <= 0.5 * it6[2])
        acc_t.add(f'{short} gravity_mag: total', f'{gm[0]:.4f}', f'vqf online 9D {vqf9[0]:.4f}',
                  f'{gm[0] / vqf9[0]:.3f}x', '<= 1.0x', gm[0] <= vqf9[0])
        acc_t.add(f'{short} gravity_mag: heading', f'{gm[1]:.4f}', f'vqf online 9D {vqf9[1]:.4f}',
                  f'{gm[1] / vqf9[1]:.3f}x', '<= 1.0x', gm[1] <= vqf9[1])
        for k, (f9, f6) in figs.items():
            if k == 'vqf 2.1.2 online':
                continue
            acc_t.add(f'{short} gravity_mag total / heading; gravity inclination',
                      f'{gm[0]:.3f} / {gm[1]:.3f}; {g:.3f}', f'{k}: {f9[0]:.3f} / {f9[1]:.3f}; {f6[2]:.3f}',
                      f'{gm[0] / f9[0]:.2f}x / {gm[1] / f9[1]:.2f}x; {g / f6[2]:.2f}x', '-', None)
        vo9, vo6 = figs['vqf offline (acausal)']
        og, ogm = offline['gravity'][2], offline['gravity_mag']
        for label, o, on_, v in (('gravity: inclination', og, g, vo6[2]),
                                 ('gravity_mag: total', ogm[0], gm[0], vo9[0]),
                                 ('gravity_mag: heading', ogm[1], gm[1], vo9[1])):
            off_t.add(f'{short} offline {label}', f'{o:.4f}', f'vqf offline {v:.4f}', f'{o / v:.3f}x', '< 1.0x',
                      o < v)
            off_t.add(f'{short} offline {label}', f'{o:.4f}', f'ours online {on_:.4f}', f'{o / on_:.3f}x',
                      '<= 0.9x', o <= 0.9 * on_)
        if name != BROAD[0]:
            continue
        body = Rotation.from_rotvec([math.pi, 0.0, 0.0])
        rates, acc = body.apply(imu.rates), body.apply(imu.accel)
        cfg = integrator_config({'correction': 'gravity'})
        mag_b = body.apply(mag.fields)
        runs = {'none': lambda: propagate(imu.stamps, rates, integrator_config({}), accel=acc),
                'gravity': lambda: filter_run(imu.stamps, rates, cfg, AidingConfig(correction='gravity'), accel=acc),
                'gravity_mag': lambda: filter_run(imu.stamps, rates, cfg, AidingConfig(correction='gravity_mag'),
                                                  accel=acc, mag_stamps=mag.stamps, mag_fields=mag_b)}
        best = {k: math.inf for k in runs}
        for _ in range(5):              # in turn, so a slow phase of the machine hits all three
            for k, f in runs.items():
                best[k] = min(best[k], per_run(f, repeat=1)[0])
        none_t, grav_t, gm_t = ((best[k],) for k in runs)
        t0 = time.perf_counter()
        filter_run(imu.stamps, rates, cfg, AidingConfig(correction='gravity_mag'), accel=acc,
                   mag_stamps=mag.stamps, mag_fields=mag_b, pure_python=True)
        py_s = time.perf_counter() - t0
        n = len(imu.stamps)
        import vqf
        t0 = time.perf_counter()
        vqf.VQF(1.0 / meta['timing']['sample_rate_hz']).updateBatch(
            np.ascontiguousarray(imu.rates), np.ascontiguousarray(imu.accel), np.ascontiguousarray(mag.fields * 1e6))
        vqf_s = (time.perf_counter() - t0) / n
        from frames_kin.core.attitude.offline import offline_run
        aid_gm = AidingConfig(correction='gravity_mag')
        off_s = per_run(lambda: offline_run(imu.stamps, rates, cfg, aid_gm, acc, mag_stamps=mag.stamps,
                                            mag_fields=mag_b), repeat=3)[0]
        vqf_in = [np.ascontiguousarray(x) for x in (imu.rates, imu.accel, mag.fields * 1e6)]
        vqf_off_s = per_run(lambda: vqf.offlineVQF(*vqf_in, 1.0 / meta['timing']['sample_rate_hz']), repeat=3)[0]
        off_t.add('offline gravity_mag, samples/s', f'{n / off_s:.0f}', f'vqf offline {n / vqf_off_s:.0f}',
                  f'{off_s / vqf_off_s:.2f}x its time', '>= 100 000 /s', n / off_s >= 1e5)
        off_t.add('offline gravity_mag against the online filter (time per sample)', f'{off_s / n * 1e6:.2f} us',
                  f'online {gm_t[0] / n * 1e6:.2f} us', f'{off_s / gm_t[0]:.2f}x', '-', None)
        for label, t in (('gravity', grav_t), ('gravity_mag', gm_t)):
            cost_t.add(f'correction {label}', f'{t[0] / n * 1e6:.2f} us', f'none {none_t[0] / n * 1e6:.2f} us',
                       f'{t[0] / none_t[0]:.2f}x', '<= 2x', t[0] <= 2 * none_t[0])
        cost_t.add('correction gravity_mag against vqf (C++ batch)', f'{gm_t[0] / n * 1e6:.2f} us',
                   f'vqf {vqf_s * 1e6:.2f} us', f'{gm_t[0] / n / vqf_s:.1f}x', '-', None)
        cost_t.add('correction gravity_mag, compiled loop against the Python loop (one run)',
                   f'{gm_t[0] / n * 1e6:.2f} us', f'Python {py_s / n * 1e6:.1f} us', f'{py_s / gm_t[0]:.0f}x faster',
                   '-', None)
        # the node's form (issue 31): the Python loop over AttitudeFilter.update, compiled step against Python step
        t0 = time.perf_counter()
        filter_run(imu.stamps, rates, cfg, AidingConfig(correction='gravity_mag'), accel=acc,
                   mag_stamps=mag.stamps, mag_fields=mag_b, per_sample=True)
        step_s = time.perf_counter() - t0
        cost_t.add("correction gravity_mag, per-sample step (the node's), compiled against Python (one run; "
                   'both with the Python loop around them) (issue 31)', f'{step_s / n * 1e6:.2f} us',
                   f'Python {py_s / n * 1e6:.1f} us', f'{py_s / step_s:.0f}x faster', '-', None)
    return [acc_t, time_t, cost_t, off_t]
