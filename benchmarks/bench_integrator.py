# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 4: accuracy of every method and of ahrs' AngularRate on the analytic motions, the
per-sample cost against a bare inline loop and ahrs, and the batch path's throughput."""
import math

import numpy as np

from common import per_run, rate, scaled, Table, us
from frames_kin.core import quaternion as Q
from frames_kin.core._native import kernels
from frames_kin.core.batch import propagate
from frames_kin.core.integrator import AttitudeIntegrator, IntegratorConfig, METHODS, PurePythonIntegrator
from frames_kin.core.motions import coning, constant_rate, fixed_axis

T0 = 1_000_000_000_000
MOTIONS = {'constant rate': constant_rate, 'fixed axis': fixed_axis, 'coning': coning}


def ours_error(method, motion, hz, seconds=60.0):
    n = int(seconds * hz)
    t = np.arange(n + 1) / hz
    q, w = MOTIONS[motion](t)
    it = AttitudeIntegrator(IntegratorConfig(integrator=method, initial_attitude_source='quaternion',
                                             initial_quaternion=tuple(q[0])))
    wl = w.tolist()
    for k in range(n + 1):
        it.update(T0 + round(t[k] * 1e9), wl[k])
    return math.degrees(Q.angle_between(it.q, tuple(q[-1])))


def ahrs_error(motion, hz, seconds=60.0):
    from ahrs.filters import AngularRate
    n = int(seconds * hz)
    t = np.arange(n + 1) / hz
    q, w = MOTIONS[motion](t)
    # ahrs steps Q[t-1] -> Q[t] with gyr[t] (the rate at the end of the interval)
    est = AngularRate(gyr=w, q0=q[0], frequency=hz)
    return math.degrees(Q.angle_between(tuple(est.Q[-1]), tuple(q[-1])))


def bare_exp_loop(ws, dt):
    q = (1.0, 0.0, 0.0, 0.0)
    for wx, wy, wz in ws:
        rx, ry, rz = wx * dt, wy * dt, wz * dt
        t = math.sqrt(rx * rx + ry * ry + rz * rz)
        c, s = math.cos(0.5 * t), math.sin(0.5 * t) / t
        bx, by, bz = s * rx, s * ry, s * rz
        w, x, y, z = q
        q = (w * c - x * bx - y * by - z * bz, w * bx + x * c + y * bz - z * by,
             w * by - x * bz + y * c + z * bx, w * bz + x * by - y * bx + z * c)
    return q


def run():
    """Return the tables."""
    acc = Table('Integrator accuracy after 60 s, degrees (issue 4)',
                'Exact attitude of each motion (frames_kin.core.motions); every method fed the same samples. '
                'ahrs.filters.AngularRate steps with the rate at the end of each interval (its convention). '
                'Targets: magnus4 >= 50x more accurate than ahrs on coning at 100 Hz; <= 1e-9 deg on constant rate.')
    for motion in MOTIONS:
        for hz in (100, 400):
            a = ahrs_error(motion, hz)
            for m in METHODS:
                e = ours_error(m, motion, hz)
                target, met = '-', None
                if m == 'magnus4' and motion == 'coning' and hz == 100:
                    target, met = '>= 50x better than ahrs', a / max(e, 1e-300) >= 50
                if m in ('magnus4', 'exp') and motion == 'constant rate':
                    target, met = '<= 1e-9 deg', e <= 1e-9
                acc.add(f'{motion}, {hz} Hz, {m}', f'{e:.3g}', f'ahrs {a:.3g}', f'{a / max(e, 1e-300):.3g}x',
                        target, met)
    cost = Table('Integrator cost per sample (issue 4)',
                 'Sequential update() with all the stream checks, 20 000 coning samples at 100 Hz. Targets: '
                 'exp <= 1.2x a bare inline loop of the same formula (plain Python, the floor for Python code); '
                 'magnus4 <= 3x exp; both >= 20x faster than ahrs AngularRate per sample. '
                 + ('update() runs its compiled hot path (frames_kin/core/_kernels.c) for a good sample in order; '
                    'the "pure Python" rows are the same class with its Python twin of that path.'
                    if kernels is not None else 'The compiled kernels are not built: Python hot path.'))
    n = 20000
    t = np.arange(n) / 100.0
    q, w = coning(t)
    wl = w.tolist()
    stamps = [T0 + round(x * 1e9) for x in t]

    def run_method(m, cls=AttitudeIntegrator):
        def f():
            it = cls(IntegratorConfig(integrator=m))
            for s, r in zip(stamps, wl):
                it.update(s, r)
        return f
    from ahrs.filters import AngularRate
    ar = AngularRate(frequency=100.0)

    def ahrs_loop():
        qq = np.array([1.0, 0.0, 0.0, 0.0])
        for k in range(2000):
            qq = ar.update(qq, w[k])
    bare_t = scaled(per_run(lambda: bare_exp_loop(wl, 0.01)), 1 / n)
    ex_t = scaled(per_run(run_method('exp')), 1 / n)
    mg_t = scaled(per_run(run_method('magnus4')), 1 / n)
    ah_t = scaled(per_run(ahrs_loop), 1 / 2000)
    bare, ex, mg, ah = bare_t[0], ex_t[0], mg_t[0], ah_t[0]
    cost.add('exp vs bare inline loop', us(ex_t), f'inline {us(bare_t)}', f'{ex / bare:.2f}x', '<= 1.2x',
             ex / bare <= 1.2)
    cost.add('magnus4 vs exp', us(mg_t), f'exp {us(ex_t)}', f'{mg / ex:.2f}x', '<= 3x', mg / ex <= 3)
    cost.add('exp vs ahrs AngularRate', us(ex_t), f'ahrs {us(ah_t)}', f'{ah / ex:.1f}x faster', '>= 20x',
             ah / ex >= 20)
    cost.add('magnus4 vs ahrs AngularRate', us(mg_t), f'ahrs {us(ah_t)}', f'{ah / mg:.1f}x faster', '>= 20x',
             ah / mg >= 20)
    if kernels is not None:
        pe_t = scaled(per_run(run_method('exp', PurePythonIntegrator)), 1 / n)
        pm_t = scaled(per_run(run_method('magnus4', PurePythonIntegrator)), 1 / n)
        cost.add('exp, pure Python, vs bare inline loop', us(pe_t), f'inline {us(bare_t)}',
                 f'{pe_t[0] / bare:.2f}x', '-', None)
        cost.add('magnus4, pure Python, vs ahrs AngularRate', us(pm_t), f'ahrs {us(ah_t)}',
                 f'{ah / pm_t[0]:.1f}x faster', '-', None)
    for m in ('exp', 'magnus4'):
        N = 1_000_000
        tt = np.arange(N) / 400.0
        _, ww = coning(tt)
        st = T0 + np.round(tt * 1e9).astype(np.int64)
        b = per_run(lambda: propagate(st, ww, IntegratorConfig(integrator=m)), repeat=3)
        cost.add(f'batch propagate, {m}, 1M samples', rate(N, b, 'samples/s'), '-', '-',
                 '>= 1 M/s', N / b[0] >= 1e6)
    return [acc, cost]
