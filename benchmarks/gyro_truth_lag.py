# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""How far the gyro stream of each real recording lags its ground truth (docs/accuracy.md),
with the estimator that ``frames-kin-replay --estimate-time-offset`` runs
(``frames_kin.core.attitude.timing``). Run: ``python benchmarks/gyro_truth_lag.py`` (needs ../shared/data/real)."""
from frames_kin.core.attitude.timing import estimate_time_offset
from support.env import DATA
from support.realdata import recording


def main():
    """Print the lag of every recording, for both sample models."""
    for folder in sorted(p for p in DATA.iterdir() if (p / 'truth_meta.yaml').exists()):
        r = recording(folder.name)
        for model in ('instantaneous', 'average'):
            off, d = estimate_time_offset(r.imu_t, r.imu_w, r.gt_t, r.gt_q, rate_model=model)
            print(f'{folder.name} ({model}): gyro lags truth by {d["lag_samples"]:+.3f} samples; '
                  f'gyro_time_offset {off * 1e3:+.3f} ms (RMS {d["rms_rad_s"]:.4f} rad/s, '
                  f'{d["rms_at_zero_rad_s"]:.4f} at 0)')


if __name__ == '__main__':
    main()
