"""Analytic motions with exact attitudes (for integrator tests and the simulator)."""
import math

import numpy as np

from frames_kin.core.quaternion import _mul_np


def constant_rate(t, w=(0.3, -0.2, 0.5)):
    """q(t) = exp(w t), body rate w."""
    w = np.asarray(w, float)
    n = np.linalg.norm(w)
    a = np.asarray(t)[:, None] * n
    q = np.concatenate([np.cos(a / 2), np.sin(a / 2) * w / n], axis=1)
    return q, np.tile(w, (len(t), 1))


def fixed_axis(t, axis=(0.2, 0.1, 1.0), amp=3.0, nu=2 * math.pi * 1.37, bias=0.3):
    """Rotation about a fixed axis with rate f(t) = bias + amp sin(nu t)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.asarray(t)
    F = bias * t + amp / nu * (1 - np.cos(nu * t))
    f = bias + amp * np.sin(nu * t)
    q = np.concatenate([np.cos(F / 2)[:, None], np.sin(F / 2)[:, None] * k], axis=1)
    return q, f[:, None] * k


def coning(t, Om=2 * math.pi * 1.0, beta=math.radians(10)):
    """Classical coning: q = A(t) B A(t)*, A = rot_z(Om t), B = rot_x(beta)."""
    t = np.asarray(t)
    A = np.stack([np.cos(Om * t / 2), 0 * t, 0 * t, np.sin(Om * t / 2)], axis=1)
    B = np.array([math.cos(beta / 2), math.sin(beta / 2), 0.0, 0.0])
    q = _mul_np(_mul_np(A, B[None, :]), A * np.array([1, -1, -1, -1]))
    w = np.stack([-Om * math.sin(beta) * np.sin(Om * t), Om * math.sin(beta) * np.cos(Om * t),
                  np.full_like(t, Om * (math.cos(beta) - 1))], axis=1)
    return q, w


MOTIONS = {'constant_rate': constant_rate, 'fixed_axis': fixed_axis, 'coning': coning}
