# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Rest detection for the attitude filter: gyro and specific force both steady.

Each signal is low-passed (``LowPass``, time constant ``tau``); the sensor is at rest once,
for ``min_duration`` seconds without a break, every gyro sample stays within ``gyro_threshold``
(rad/s) of its low-passed value, every specific-force sample within ``accel_threshold``
(m/s^2) of its own, and no low-passed rate component exceeds ``max_rate`` (a turn that is
slow but steady is not rest). The low-passed rate at rest is the bias measurement.
"""
from .lowpass import LowPass

__all__ = ['RestDetector']


class RestDetector:
    """``gyro(w, dt)`` and ``accel(f, dt)`` per sample; ``at_rest`` and ``gyro_lp`` after."""

    __slots__ = ('gyro_threshold', 'accel_threshold', 'min_duration', 'max_rate',
                 '_lp_w', '_lp_f', 'gyro_lp', 'steady_t', 'at_rest')

    def __init__(self, tau, gyro_threshold, accel_threshold, min_duration, max_rate):
        """Thresholds in rad/s and m/s^2, times in s."""
        self.gyro_threshold = gyro_threshold
        self.accel_threshold = accel_threshold
        self.min_duration = min_duration
        self.max_rate = max_rate
        self._lp_w = LowPass(3, tau)
        self._lp_f = LowPass(3, tau)
        self.reset()

    def reset(self):
        """Forget everything (a restart of the stream)."""
        self._lp_w.reset()
        self._lp_f.reset()
        self.gyro_lp = [0.0, 0.0, 0.0]
        self.steady_t = 0.0
        self.at_rest = False

    def gyro(self, w, dt):
        """A gyro sample (rad/s, body): a deviation or a steady turn ends the rest."""
        lp = self._lp_w.step(w, dt)
        d0, d1, d2 = w[0] - lp[0], w[1] - lp[1], w[2] - lp[2]
        m = self.max_rate
        if (d0 * d0 + d1 * d1 + d2 * d2 >= self.gyro_threshold * self.gyro_threshold
                or not (-m <= lp[0] <= m and -m <= lp[1] <= m and -m <= lp[2] <= m)):
            self.steady_t = 0.0
            self.at_rest = False
        self.gyro_lp = lp

    def accel(self, f, dt):
        """A specific-force sample (m/s^2, body): steady long enough means rest."""
        lp = self._lp_f.step(f, dt)
        d0, d1, d2 = f[0] - lp[0], f[1] - lp[1], f[2] - lp[2]
        if d0 * d0 + d1 * d1 + d2 * d2 >= self.accel_threshold * self.accel_threshold:
            self.steady_t = 0.0
            self.at_rest = False
        else:
            self.steady_t += dt
            if self.steady_t >= self.min_duration:
                self.at_rest = True
