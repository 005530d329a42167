# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Motions with exact attitudes (closed forms): the simulator's scenarios and the tests' oracles.

Each function takes times t (s, array) and returns ``(q_frd_ned (N, 4), w_frd_ned (N, 3))``
with the body rate exact for the attitude (rad/s, frd).
"""
import math

import numpy as np

from .geometry.euler import body_rates_from_euler321_rates, quaternion_from_euler321
from .geometry.quaternion import multiply_arrays, rotate_vector


def constant_rate(t, w=(0.3, -0.2, 0.5)):
    """q(t) = exp(w t): a constant body rate."""
    w = np.asarray(w, float)
    n = np.linalg.norm(w)
    a = np.asarray(t)[:, None] * n
    return np.concatenate([np.cos(a / 2), np.sin(a / 2) * w / n], axis=1), np.tile(w, (len(t), 1))


def fixed_axis(t, axis=(0.2, 0.1, 1.0), amp=3.0, nu=2 * math.pi * 1.37, bias=0.3):
    """About a fixed axis with rate bias + amp sin(nu t)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.asarray(t)
    F = bias * t + amp / nu * (1 - np.cos(nu * t))
    f = bias + amp * np.sin(nu * t)
    return np.concatenate([np.cos(F / 2)[:, None], np.sin(F / 2)[:, None] * k], axis=1), f[:, None] * k


def coning(t, om=2 * math.pi * 1.0, beta=math.radians(10)):
    """Classical coning: q = A(t) B A(t)*, A = rot_z(om t), B = rot_x(beta)."""
    t = np.asarray(t)
    A = np.stack([np.cos(om * t / 2), 0 * t, 0 * t, np.sin(om * t / 2)], axis=1)
    B = np.array([math.cos(beta / 2), math.sin(beta / 2), 0.0, 0.0])
    q = multiply_arrays(multiply_arrays(A, B[None, :]), A * np.array([1, -1, -1, -1]))
    w = np.stack([-om * math.sin(beta) * np.sin(om * t), om * math.sin(beta) * np.cos(om * t),
                  np.full_like(t, om * (math.cos(beta) - 1))], axis=1)
    return q, w


def tumbling(t, w1=0.7, w2=-1.3, w3=2.1):
    """A body tumbling about all axes: q = rot_z(w1 t) rot_y(w2 t) rot_x(w3 t).

    Body rate: C* B* (w1 z) B C + C* (w2 y) C + w3 x, with B = rot_y, C = rot_x.
    """
    t = np.asarray(t)
    z = np.zeros_like(t)

    def rot(axis, a):
        q = np.stack([np.cos(a / 2), z, z, z], axis=1)
        q[:, axis + 1] = np.sin(a / 2)
        return q
    A, B, C = rot(2, w1 * t), rot(1, w2 * t), rot(0, w3 * t)
    q = multiply_arrays(multiply_arrays(A, B), C)
    conj = np.array([1, -1, -1, -1])
    BC = multiply_arrays(B, C)
    wz = rotate_vector(BC * conj, np.tile([0.0, 0.0, w1], (len(t), 1)))
    wy = rotate_vector(C * conj, np.tile([0.0, w2, 0.0], (len(t), 1)))
    return q, wz + wy + np.array([w3, 0.0, 0.0])


def _smooth_steps(t, steps):
    """Sum of smooth steps a * s((t - t0)/T), s = (1 + tanh)/2, and its time derivative."""
    v = np.zeros_like(t)
    d = np.zeros_like(t)
    for t0, T, a in steps:
        x = (t - t0) / T
        v += a * 0.5 * (1 + np.tanh(x))
        d += a * 0.5 / T / np.cosh(x) ** 2
    return v, d


def manoeuvre(t):
    """A vehicle-like sequence: level, bank into a 90 deg turn, climb, roll out, descend."""
    t = np.asarray(t, float)
    r, dr = _smooth_steps(t, [(3, 0.8, math.radians(35)), (9, 0.8, math.radians(-35)),
                              (15, 0.6, math.radians(-20)), (19, 0.6, math.radians(20))])
    p, dp = _smooth_steps(t, [(11, 1.0, math.radians(12)), (16, 1.0, math.radians(-20)),
                              (22, 1.0, math.radians(8))])
    y, dy = _smooth_steps(t, [(6, 1.5, math.radians(90)), (17, 1.2, math.radians(-45))])
    y = y + math.radians(30)
    q = np.array([quaternion_from_euler321(a, b, c) for a, b, c in zip(r, p, y)])
    w = np.array([body_rates_from_euler321_rates(a, b, da, db, dc)
                  for a, b, da, db, dc in zip(r, p, dr, dp, dy)])
    return q, w


SCENARIOS = {'constant_rate': constant_rate, 'fixed_axis': fixed_axis, 'coning': coning,
             'tumbling': tumbling, 'manoeuvre': manoeuvre}
