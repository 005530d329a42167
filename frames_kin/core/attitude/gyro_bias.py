# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Online gyro bias: a three-state Kalman filter fed by rest and by the inclination correction.

State: the bias ``b`` (rad/s, body axes) and its covariance ``P`` ((rad/s)^2). Each step:
- ``P`` grows on its diagonal by ``sigma_forget^2 dt / forgetting_time`` (a bias that drifts
  by about ``sigma_forget`` = 0.1 deg/s per ``forgetting_time``), never past its initial value;
- at rest, the low-passed rate measures ``b`` directly (variance ``w_rest``);
- in motion, the inclination correction measures the bias's horizontal components: a bias
  error ``db`` tilts the estimate at ``R db`` (R: body -> levelled frame), which the correction
  takes back, so ``-w_corr + lp(R b) = lp(R) b_true`` (both low-passed as the specific force is);
  the vertical row (nothing measures it) is a weak pull to zero.
Measurement variances follow from a target steady-state sigma ``s``: ``w = s^4 / V + s^2``
with ``V`` the growth per step, so the filter settles near ``s`` whatever the sample rate.
Disagreements and the bias are clipped to ``clip`` (rad/s).
"""
import math

__all__ = ['BiasEstimator']

SIGMA_FORGET = math.radians(0.1)        # rad/s per forgetting_time (the drift the filter tracks)


class BiasEstimator:
    """``b``, ``P`` and one ``update`` per specific-force sample."""

    __slots__ = ('sigma_init', 'forgetting_time', 'clip', 'sigma_motion', 'vertical_factor',
                 'sigma_rest', 'b', 'P')

    def __init__(self, sigma_init, forgetting_time, clip, sigma_motion, vertical_factor,
                 sigma_rest, b0=(0.0, 0.0, 0.0)):
        """Sigmas and ``clip`` in rad/s, ``forgetting_time`` in s."""
        self.sigma_init = sigma_init
        self.forgetting_time = forgetting_time
        self.clip = clip
        self.sigma_motion = sigma_motion
        self.vertical_factor = vertical_factor
        self.sigma_rest = sigma_rest
        self.reset(b0)

    def reset(self, b0=(0.0, 0.0, 0.0)):
        """Bias ``b0`` with the initial uncertainty."""
        self.b = [float(x) for x in b0]
        p0 = self.sigma_init * self.sigma_init
        self.P = [[p0, 0.0, 0.0], [0.0, p0, 0.0], [0.0, 0.0, p0]]

    def update(self, dt, H, e, at_rest):
        """One step: ``P`` grows over ``dt``; then, with ``H`` (3x3 rows) and the disagreement
        ``e = y - H b`` (rad/s), the Kalman update. ``H is None`` skips the update."""
        P = self.P
        v = SIGMA_FORGET * SIGMA_FORGET * dt / self.forgetting_time
        p0 = self.sigma_init * self.sigma_init
        for i in range(3):
            if P[i][i] < p0:
                P[i][i] += v
        if H is None or v <= 0.0:
            return
        if at_rest:
            s = self.sigma_rest * self.sigma_rest
            w = s * s / v + s
            W = (w, w, w)
        else:
            s = self.sigma_motion * self.sigma_motion
            w = s * s / v + s
            W = (w, w, w / max(self.vertical_factor, 1e-10))
        c = self.clip
        e = [min(max(x, -c), c) for x in e]
        # S = H P H^T + W;  K = P H^T S^-1 (sums written out: the compiled twin adds in this
        # order, and sum() compensates from Python 3.12 on)
        PHt = [[P[i][0] * H[j][0] + P[i][1] * H[j][1] + P[i][2] * H[j][2] for j in range(3)]
               for i in range(3)]
        S = [[H[i][0] * PHt[0][j] + H[i][1] * PHt[1][j] + H[i][2] * PHt[2][j] for j in range(3)]
             for i in range(3)]
        for i in range(3):
            S[i][i] += W[i]
        Si = _inverse3(S)
        K = [[PHt[i][0] * Si[0][j] + PHt[i][1] * Si[1][j] + PHt[i][2] * Si[2][j] for j in range(3)]
             for i in range(3)]
        b = self.b
        for i in range(3):
            b[i] = min(max(b[i] + K[i][0] * e[0] + K[i][1] * e[1] + K[i][2] * e[2], -c), c)
        # P -= K H P
        KH = [[K[i][0] * H[0][j] + K[i][1] * H[1][j] + K[i][2] * H[2][j] for j in range(3)]
              for i in range(3)]
        self.P = [[P[i][j] - (KH[i][0] * P[0][j] + KH[i][1] * P[1][j] + KH[i][2] * P[2][j])
                   for j in range(3)] for i in range(3)]


def _inverse3(A):
    (a, b, c), (d, e, f), (g, h, i) = A
    A0, B0, C0 = e * i - f * h, -(d * i - f * g), d * h - e * g
    det = a * A0 + b * B0 + c * C0
    r = 1.0 / det
    return [[A0 * r, -(b * i - c * h) * r, (b * f - c * e) * r],
            [B0 * r, (a * i - c * g) * r, -(a * f - c * d) * r],
            [C0 * r, -(a * h - b * g) * r, (a * e - b * d) * r]]
