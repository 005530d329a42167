# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""How far the gyro stream of each real recording lags its ground truth (docs/accuracy.md).

The truth's mean body rate over [t_i, t_i+1] (from consecutive ground-truth quaternions, at
the interval's midpoint) is compared with the bias-corrected gyro, linearly interpolated at the
midpoint + tau; the tau with the least RMS difference after motion start is the lag.
Run: ``python benchmarks/gyro_truth_lag.py`` (needs ../shared/data/real).
"""
import pathlib
import sys

import numpy as np
import yaml

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / 'test'))

from frames_kin.core import quaternion as Q  # noqa: E402

DATA = HERE.parents[1] / 'shared' / 'data' / 'real'


def lag_in_samples(folder):
    """(best lag in samples, RMS rad/s at it, RMS at lag 0) for one recording."""
    from test_integrator import read_bag          # the tests' bag reader (test/ is on sys.path)
    meta = yaml.safe_load((folder / 'truth_meta.yaml').read_text())
    imu_t, imu_w, gt_t, gt_q = read_bag(folder)
    w = imu_w - np.array(meta['rest_period']['gyro_bias_rad_s'])
    dt = float(np.median(np.diff(imu_t)))
    one = np.diff(gt_t) == dt
    dq = Q.multiply(Q.conjugate(gt_q[:-1][one]), gt_q[1:][one])
    w_truth = np.array([Q.rotation_vector_from_quaternion(tuple(x)) for x in dq]) / (dt * 1e-9)
    mid = (gt_t[:-1][one] + gt_t[1:][one]) / 2.0 - imu_t[0]
    moving = mid > imu_t[meta['motion_start']['index']] - imu_t[0]
    t = (imu_t - imu_t[0]).astype(float)
    taus = np.linspace(-3.0, 3.0, 121)
    rms = []
    for tau in taus:
        g = np.stack([np.interp(mid + tau * dt, t, w[:, j]) for j in range(3)], 1)
        rms.append(float(np.sqrt(np.mean(np.sum((g - w_truth)[moving] ** 2, 1)))))
    k = int(np.argmin(rms))
    return float(taus[k]), rms[k], rms[60]


def main():
    """Print the lag of every recording."""
    for folder in sorted(p for p in DATA.iterdir() if (p / 'truth_meta.yaml').exists()):
        tau, best, zero = lag_in_samples(folder)
        print(f'{folder.name}: gyro lags truth by {tau:+.2f} samples (RMS {best:.4f} rad/s; '
              f'{zero:.4f} at 0)')


if __name__ == '__main__':
    main()
