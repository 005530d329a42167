# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Second-order Butterworth low-pass over a small vector, for the attitude filter.

Parametrised by the time constant ``tau`` (s) of the step response's non-oscillating part:
cut-off ``fc = sqrt(2) / (2 pi tau)``, discretised with the pre-warped bilinear transform
for the sample period ``dt`` of each step. A filter that has not yet seen ``tau`` seconds of
input outputs the running mean instead and then starts from that mean in steady state, so
the output does not depend on one first sample. ``dt`` may change between steps (stamped
samples): the state is carried over assuming steady state, so a changed ``dt`` causes no
jump. Plain floats throughout (the compiled twin in ``_filter.c`` does the same
arithmetic in the same order).
"""
import math

__all__ = ['butterworth2', 'LowPass']


def butterworth2(tau, dt):
    """``(b0, b1, b2, a1, a2)`` of the second-order low-pass (``a0 = 1``).

    ``tau < dt / 2`` (cut-off above 90 % of Nyquist) passes the input through.
    """
    if tau < 0.5 * dt:
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    c = math.tan(math.pi * (math.sqrt(2.0) / (2.0 * math.pi * tau)) * dt)
    d = c * c + math.sqrt(2.0) * c + 1.0
    b0 = c * c / d
    return (b0, 2.0 * b0, b0, 2.0 * (c * c - 1.0) / d, (1.0 - math.sqrt(2.0) * c + c * c) / d)


class LowPass:
    """A ``LowPass(n, tau)`` filters n-vectors; ``step(x, dt)`` returns the filtered list."""

    __slots__ = ('n', 'tau', 'dt', 'coef', 's0', 's1', 'count', 'sum', 'y', 'seeded')

    def __init__(self, n, tau):
        """``n`` components, time constant ``tau`` (s, > 0)."""
        self.n = n
        self.tau = float(tau)
        self.reset()

    def reset(self):
        """Back to the averaging start."""
        self.dt = 0.0
        self.coef = None
        self.s0 = None                 # transposed direct form II state; None while averaging
        self.s1 = None
        self.count = 0                 # samples averaged so far
        self.sum = [0.0] * self.n
        self.y = [0.0] * self.n        # last output
        self.seeded = False            # start in steady state at y with the first dt

    def seed(self, x):
        """Start in steady state at ``x`` once the first sample period is known."""
        self.reset()
        self.y = [float(v) for v in x]
        self.seeded = True

    def start_at(self, x, dt):
        """Start in steady state at ``x`` (no averaging phase), for sample period ``dt``."""
        self._coefficients(dt)
        b0, b1, b2, a1, a2 = self.coef
        self.s0 = [v * (1.0 - b0) for v in x]
        self.s1 = [v * (b2 - a2) for v in x]
        self.y = [float(v) for v in x]

    def _coefficients(self, dt):
        old = self.coef
        self.coef = butterworth2(self.tau, dt)
        self.dt = dt
        if old is not None and self.s0 is not None:
            # keep the output continuous: the state of the new filter in the same steady state
            ob0, ob1, _, oa1, _ = old
            b0, b1, _, a1, _ = self.coef
            y = self.y
            self.s0 = [s + (ob0 - b0) * v for s, v in zip(self.s0, y)]
            self.s1 = [s + (ob1 - b1 - oa1 + a1) * v for s, v in zip(self.s1, y)]

    def step(self, x, dt):
        """Filter one sample ``x`` (n floats) taken ``dt`` s after the previous one.

        ``dt = 0`` (the first sample of a stream, whose period is not known yet) only counts
        towards the averaging start; once filtering, such a sample is skipped.
        """
        if self.s0 is None and self.seeded:
            if dt <= 0.0:
                return self.y
            self.start_at(self.y, dt)
        if self.s0 is None:
            # averaging start: the mean of the samples so far, for tau seconds' worth of them
            self.count += 1
            self.sum = [s + v for s, v in zip(self.sum, x)]
            y = [s / self.count for s in self.sum]
            self.y = y
            if dt > 0.0 and self.count * dt >= self.tau:
                self.start_at(y, dt)
            return y
        if dt <= 0.0:
            return self.y
        if dt != self.dt:
            self._coefficients(dt)
        b0, b1, b2, a1, a2 = self.coef
        s0, s1 = self.s0, self.s1
        y = [b0 * v + s for v, s in zip(x, s0)]
        self.s0 = [b1 * v - a1 * o + s for v, o, s in zip(x, y, s1)]
        self.s1 = [b2 * v - a2 * o for v, o in zip(x, y)]
        self.y = y
        return y
