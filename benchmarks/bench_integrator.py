# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The integrator: accuracy of every method on analytic motions for both sample models (with
ahrs' AngularRate and the classical coning algorithms as peers), fast coning, stamp patterns
that drivers produce, the real recordings, and the per-sample cost (issues 4, 14, 19)."""
import math

import numpy as np

from common import per_run, rate, scaled, Table, us
from frames_kin.core._native import kernels
from frames_kin.core.attitude.batch import propagate
from frames_kin.core.attitude.integrator import AttitudeIntegrator, IntegratorConfig, METHODS, PurePythonIntegrator
from frames_kin.core.geometry import quaternion as Q
from frames_kin.core.motions import coning, constant_rate, fixed_axis, tumbling
from frames_kin.tools.simulate import interval_means

T0 = 1_000_000_000_000
MOTIONS = {'constant rate': constant_rate, 'fixed axis': fixed_axis, 'coning': coning, 'tumbling': tumbling}
DEFAULT = IntegratorConfig().integrator


def samples(f, hz, seconds, model):
    t = np.arange(int(round(seconds * hz)) + 1) / hz
    q, w = f(t)
    if model == 'average':
        w = interval_means(f, t, 1.0 / hz)
    return t, q, w


def ours_error(method, f, hz, seconds=60.0, model='instantaneous'):
    """deg after ``seconds``, started from the exact attitude."""
    t, q, w = samples(f, hz, seconds, model)
    cfg = IntegratorConfig(integrator=method, rate_model=model, initial_quaternion=tuple(q[0]))
    out, _ = propagate(T0 + np.round(t * 1e9).astype(np.int64), w, cfg)
    return math.degrees(Q.angle_between(tuple(out[-1]), tuple(q[-1])))


def ahrs_error(f, hz, seconds=60.0):
    from ahrs.filters import AngularRate
    t, q, w = samples(f, hz, seconds, 'instantaneous')
    est = AngularRate(gyr=w, q0=q[0], frequency=hz)     # steps Q[t-1] -> Q[t] with gyr[t]
    return math.degrees(Q.angle_between(tuple(est.Q[-1]), tuple(q[-1])))


def classic_error(n, f, hz, seconds=60.0):
    """The n-sample coning algorithm (Ignagni; n = 2, 3) on increments, one attitude update per
    n samples (deg). Two: phi = a1 + a2 + 2/3 a1 x a2; three: sum + 33/80 a1 x a3 + 57/80 a2 x (a3 - a1)."""
    t, q, w = samples(f, hz, seconds, 'average')
    d = w / hz
    qq = tuple(q[0])
    k = 1
    while k + n - 1 < len(t):
        a = d[k:k + n]
        if n == 2:
            phi = a[0] + a[1] + (2.0 / 3.0) * np.cross(a[0], a[1])
        else:
            phi = a.sum(0) + 33.0 / 80.0 * np.cross(a[0], a[2]) + 57.0 / 80.0 * np.cross(a[1], a[2] - a[0])
        qq = Q.multiply(qq, Q.quaternion_from_rotation_vector(tuple(phi)))
        k += n
    return math.degrees(Q.angle_between(qq, tuple(q[k - 1])))


def accuracy_tables():
    acc = Table('Integrator accuracy after 60 s, degrees (issues 4 and 14)',
                'Exact attitude of each motion (frames_kin.core.motions); every method fed the same samples: the '
                'exact rate at each stamp (instantaneous) or its exact mean over the interval before it (average, '
                '16-point Gauss-Legendre of the exact rate). Peers: ahrs.filters.AngularRate (instantaneous; it steps '
                'with the rate at the end of each interval) and, under average, the classical two- and three-sample '
                'coning algorithms (one update per 2 or 3 increments). Targets: the default >= 50x ahrs on coning at '
                '100 Hz; exp and the Magnus methods <= 1e-9 deg on a constant rate.')
    for motion, f in MOTIONS.items():
        for hz in (100, 400):
            a = ahrs_error(f, hz)
            c2, c3 = classic_error(2, f, hz), classic_error(3, f, hz)
            for model in ('instantaneous', 'average'):
                for m in METHODS:
                    e = ours_error(m, f, hz, model=model)
                    target, met = '-', None
                    if m == DEFAULT and motion == 'coning' and hz == 100 and model == 'instantaneous':
                        target, met = '>= 50x better than ahrs', a / max(e, 1e-300) >= 50
                    if m in ('magnus6', 'magnus4', 'exp') and motion == 'constant rate':
                        target, met = '<= 1e-9 deg', e <= 1e-9
                    peer = (f'ahrs {a:.3g}' if model == 'instantaneous'
                            else f'two-sample {c2:.3g}, three-sample {c3:.3g}')
                    ref = a if model == 'instantaneous' else min(c2, c3)
                    acc.add(f'{motion}, {hz} Hz, {model}, {m}', f'{e:.3g}', peer, f'{ref / max(e, 1e-300):.3g}x',
                            target, met)
    fast = Table('Fast coning: the default against exp (issue 14)',
                 '100 Hz, 7 deg half-angle, 60 s, the cone frequency set by the samples per cycle; both sample models. '
                 'Targets for the default method: >= 100x exp at 33 samples per cycle and >= 50x at 20.')
    for spc in (100, 50, 33, 20, 10):
        f = (lambda t, spc=spc: coning(t, om=2 * math.pi * 100 / spc, beta=math.radians(7)))
        for model in ('instantaneous', 'average'):
            ex = ours_error('exp', f, 100, model=model)
            row = {m: ours_error(m, f, 100, model=model) for m in ('magnus4', 'magnus6')}
            for m, e in row.items():
                target, met = '-', None
                if m == DEFAULT and spc in (33, 20):
                    need = 100 if spc == 33 else 50
                    target, met = f'>= {need}x exp', ex / e >= need
                extra = ''
                if model == 'average':
                    extra = f', two-sample {classic_error(2, f, 100):.3g}, three-sample {classic_error(3, f, 100):.3g}'
                fast.add(f'{spc} samples per cycle, {model}, {m}', f'{e:.3g} deg', f'exp {ex:.3g} deg{extra}',
                         f'{ex / e:.0f}x', target, met)
    return [acc, fast]


def pattern(name, t, rng):
    s = t.copy()
    keep = np.ones(len(t), bool)
    if name.startswith('bunched'):
        gap = float(name.split()[1].replace('us', 'e-6'))
        for k in range(0, len(t) - 1, 2):
            s[k] = s[k + 1] - gap
    elif name == 'triplets 10 us':
        for k in range(0, len(t) - 2, 3):
            s[k], s[k + 1] = s[k + 2] - 20e-6, s[k + 2] - 10e-6
    elif name == 'jitter +-1 ms':
        s = s + rng.uniform(-1e-3, 1e-3, len(t))
    elif name == '10% dropped':
        keep = rng.random(len(t)) > 0.1
        keep[0] = True
    elif name == '200 -> 100 Hz':
        s = np.concatenate([t[:len(t) // 2], t[len(t) // 2] + np.arange(len(t) - len(t) // 2) / 100.0])
    return s, keep


PATTERNS = ['regular', 'bunched 10us', 'bunched 100us', 'bunched 1000us', 'triplets 10 us', 'jitter +-1 ms',
            '10% dropped', '200 -> 100 Hz']


def pattern_error(name, method, motion, seed, noise=0.01):
    """deg after 5 s at 200 Hz (the issue's set-up: rates of the true times, stamps moved)."""
    rng = np.random.default_rng(seed)
    t = np.arange(5 * 200 + 1) / 200.0
    s, keep = pattern(name, t, rng)
    tt = s if name == '200 -> 100 Hz' else t            # where the samples really are
    if motion == 'z':
        q = np.stack([np.cos((1 - np.cos(np.pi * tt)) / np.pi / 2), 0 * tt, 0 * tt,
                      np.sin((1 - np.cos(np.pi * tt)) / np.pi / 2)], 1)
        w = np.zeros((len(tt), 3))
        w[:, 2] = np.sin(np.pi * tt)
    else:
        q, w = coning(tt, om=2 * math.pi * 2.0, beta=math.radians(10))
    w = w + noise * rng.normal(size=w.shape)
    cfg = IntegratorConfig(integrator=method, initial_quaternion=tuple(q[0]))
    out, _ = propagate(T0 + np.round(s[keep] * 1e9).astype(np.int64), w[keep], cfg)
    err = math.degrees(Q.angle_between(tuple(out[-1]), tuple(q[keep][-1])))
    if motion == 'z':                                      # signed yaw error, as the table
        yaw = 2 * math.atan2(out[-1][3], out[-1][0])
        return math.degrees(yaw - 2 * math.atan2(q[keep][-1][3], q[keep][-1][0]))
    return err


def pattern_table():
    t = Table('Stamp patterns drivers produce (issue 19)',
              '200 Hz for 5 s, rates of the true sample times with their stamps moved as a driver moves them: '
              'bunched (every other stamp moved to lie 10 us / 100 us / 1 ms before the next, USB and serial drivers '
              'stamping on receipt), triplets, jitter, dropped samples, a rate change. Motions: 1 rad/s sin(pi t) '
              "about z (the issue's; signed yaw error, deg) and 2 Hz coning (angle error, deg); gyro noise "
              '0.01 rad/s. '
              'Ours: the default and magnus4, mean |error| over 6 noise seeds (seed 0 alone in brackets); peer: exp. '
              'Target: never much worse than exp (<= 1.3x exp + 0.005 deg, mean over seeds).')
    for motion in ('z', 'coning'):
        for name in PATTERNS:
            ex = [pattern_error(name, 'exp', motion, s) for s in range(6)]
            for m in METHODS:
                if m == 'exp':
                    continue
                e = [pattern_error(name, m, motion, s) for s in range(6)]
                mo, mx = np.mean(np.abs(e)), np.mean(np.abs(ex))
                poly = m in ('magnus6', 'magnus4')
                t.add(f'{"sin(pi t) about z" if motion == "z" else "coning"}, {name}, {m}',
                      f'{mo:.3f} ({e[0]:+.3f})', f'exp {mx:.3f} ({ex[0]:+.3f})', f'{mo / mx:.2f}x',
                      '<= 1.3x + 0.005' if poly else '-', mo <= 1.3 * mx + 0.005 if poly else None)
    return t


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


def cost_table():
    cost = Table('Integrator cost per sample (issues 4 and 14)',
                 'Sequential update() with all the stream checks, 20 000 coning samples at 100 Hz. Targets: '
                 'exp <= 1.2x a bare inline loop of the same formula (plain Python, the floor for Python code); '
                 'magnus4 <= 3x exp; both >= 20x faster than ahrs AngularRate per sample; magnus6 <= 2x magnus4 on '
                 'the compiled path and on the Python path alike. '
                 + ('update() runs its compiled hot path (frames_kin/core/_integrator.c) for a good sample in order; '
                    'the "pure Python" rows are the same class with its Python twin of that path.'
                    if kernels is not None else 'The compiled kernels are not built: Python hot path.'))
    n = 20000
    t = np.arange(n) / 100.0
    q, w = coning(t)
    wl = w.tolist()
    stamps = [T0 + round(x * 1e9) for x in t]

    def run_method(m, cls=AttitudeIntegrator, model='instantaneous'):
        def f():
            it = cls(IntegratorConfig(integrator=m, rate_model=model))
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
    ah_t = scaled(per_run(ahrs_loop), 1 / 2000)
    tm = {m: scaled(per_run(run_method(m)), 1 / n) for m in ('exp', 'magnus4', 'magnus6')}
    bare, ah = bare_t[0], ah_t[0]
    ex, mg, m6 = tm['exp'][0], tm['magnus4'][0], tm['magnus6'][0]
    cost.add('exp vs bare inline loop', us(tm['exp']), f'inline {us(bare_t)}', f'{ex / bare:.2f}x', '<= 1.2x',
             ex / bare <= 1.2)
    cost.add('magnus4 vs exp', us(tm['magnus4']), f'exp {us(tm["exp"])}', f'{mg / ex:.2f}x', '<= 3x', mg / ex <= 3)
    cost.add('magnus6 vs magnus4', us(tm['magnus6']), f'magnus4 {us(tm["magnus4"])}', f'{m6 / mg:.2f}x', '<= 2x',
             m6 / mg <= 2)
    for m in ('exp', 'magnus4', 'magnus6'):
        cost.add(f'{m} vs ahrs AngularRate', us(tm[m]), f'ahrs {us(ah_t)}', f'{ah / tm[m][0]:.1f}x faster', '>= 20x',
                 ah / tm[m][0] >= 20)
    avg = scaled(per_run(run_method('magnus6', model='average')), 1 / n)
    cost.add('magnus6, average rates, vs instantaneous', us(avg), f'instantaneous {us(tm["magnus6"])}',
             f'{avg[0] / m6:.2f}x', '-', None)
    if kernels is not None:
        pt = {m: scaled(per_run(run_method(m, PurePythonIntegrator)), 1 / n) for m in ('exp', 'magnus4', 'magnus6')}
        cost.add('exp, pure Python, vs bare inline loop', us(pt['exp']), f'inline {us(bare_t)}',
                 f'{pt["exp"][0] / bare:.2f}x', '-', None)
        cost.add('magnus6 vs magnus4, pure Python', us(pt['magnus6']), f'magnus4 {us(pt["magnus4"])}',
                 f'{pt["magnus6"][0] / pt["magnus4"][0]:.2f}x', '<= 2x', pt['magnus6'][0] / pt['magnus4'][0] <= 2)
        cost.add('magnus6, pure Python, vs ahrs AngularRate', us(pt['magnus6']), f'ahrs {us(ah_t)}',
                 f'{ah / pt["magnus6"][0]:.1f}x faster', '-', None)
    for m in ('exp', 'magnus4', 'magnus6'):
        N = 1_000_000
        tt = np.arange(N) / 400.0
        _, ww = coning(tt)
        st = T0 + np.round(tt * 1e9).astype(np.int64)
        b = per_run(lambda: propagate(st, ww, IntegratorConfig(integrator=m)), repeat=3)
        cost.add(f'batch propagate, {m}, 1M samples', rate(N, b, 'samples/s'), '-', '-',
                 '>= 1 M/s', N / b[0] >= 1e6)
    return cost


def realdata_table():
    """RMS over every truth sample of the shared recordings, every Magnus method against exp."""
    from support.env import DATA
    from support.realdata import README_FIGURES, recording
    t = Table('Real recordings: RMS over every ground-truth sample, degrees (issues 14 and 18)',
              'The shared BROAD and RepoIMU recordings, gyro only, from the first truth sample, bias = the rest-period '
              "mean (the data README's set-up; the harness reproduces its figures to 0.01 deg), for both sample "
              'models '
              'with and without the gyro_time_offset estimated from the recording. In brackets: the same with the '
              'constant bias fitted to the truth for each method (what is left is the integration). The rule '
              '(issue 29 item 4, option (a)): the default no worse than exp (within 1e-3 deg) with the fitted bias, '
              "which separates the integrator's error from the bias estimate's; with the rest bias a guard: no worse "
              "than exp by more than 0.1 % of exp's RMS. Both held by test/test_realdata.py in every row.")
    if not DATA.is_dir():
        t.add('the recordings', 'absent', '-', '-', '-', None)
        return t
    for name in sorted(README_FIGURES):
        r = recording(name)
        for model in ('instantaneous', 'average'):
            off = r.time_offset(model)
            for o, label in ((0.0, 'no offset'), (off, f'offset {off * 1e3:+.2f} ms')):
                ex = r.rms(r.run('exp', model, o))
                exf, _ = r.rms_fitted_bias('exp', model, o)
                for m in ('magnus4', 'magnus6'):
                    e = r.rms(r.run(m, model, o))
                    ef, _ = r.rms_fitted_bias(m, model, o)
                    target = m == DEFAULT
                    t.add(f'{name.split("_")[0]}_{name.split("_")[1]}, {model}, {label}, {m}',
                          f'{e:.4f} ({ef:.4f})', f'exp {ex:.4f} ({exf:.4f})', f'{e - ex:+.4f} ({ef - exf:+.4f})',
                          '(fitted) <= exp + 1e-3; rest <= exp + 0.1 %' if target else '-',
                          (ef <= exf + 1e-3 and e <= ex * 1.001) if target else None)
    return t


def one_step_coning(r, c):
    """The rest-bias RMS (deg) of the increments read as interval means and composed with the
    classical one-step coning correction phi_k = a_k + c a_{k-1} x a_k (c = 1/12; 0: the plain
    product of exp(a_k)); the update rule is written here, apart from the library's methods, as
    a second opinion (the quaternion helpers are the library's)."""
    t, w = r.imu_t[r.start:], r.imu_w[r.start:] - np.array(r.bias)
    a = w[1:] * (np.diff(t) / 1e9)[:, None]
    q = np.empty((len(t), 4))
    q[0] = r.gt_q[0]
    qq, prev = tuple(q[0]), np.zeros(3)
    for k in range(len(a)):
        qq = Q.multiply(qq, Q.quaternion_from_rotation_vector(tuple(a[k] + c * np.cross(prev, a[k]))))
        q[k + 1], prev = qq, a[k]
    return r.rms(q)


#: Biases drawn around the rest-period mean with its sampling error, and the batches that estimate it.
BIAS_DRAWS, BIAS_BATCHES = 20, 20


def rest_bias_table():
    """broad_11's rows where the default is above exp with the rest bias: whether a classical
    coning correction does the same, and whether the noise of the rest mean explains it."""
    from support.env import DATA
    from support.realdata import recording
    name = 'broad_11_undisturbed_slow_translation_B'
    t = Table('broad_11 with the rest bias: the coning correction against exp (issue 14)',
              'The rows of the table above where the default is above exp with the rest-period bias. The classical '
              'one-step coning correction on the same increments (its update rule written in the benchmark, apart '
              "from the library's methods) against its own plain product; and each difference over "
              f'{BIAS_DRAWS} biases drawn from a normal distribution around the rest-period mean with its '
              f'sampling error per axis ({BIAS_BATCHES} batch means). That is the noise of the rest mean only, not '
              'the drift of the bias during the motion, which no method controls. Where the coning term points: the '
              'cosine between what it changes and the error of exp (rotation vectors at the truth samples), and '
              'its mean rate beside the difference of the biases fitted for each method. Last, the difference with the '
              'comparison instant moved, as gyro_time_offset moves it (0, half, all and 1.5 times the estimated '
              'lag): an offset leaves every step as it is and moves only the instant the state is compared at.')
    if not (DATA / name).is_dir():
        t.add('the recording', 'absent', '-', '-', '-', None)
        return t
    r = recording(name)
    r0, r1 = r.meta['rest_period']['index_range']
    means = np.array([b.mean(0) for b in np.array_split(r.imu_w[r0:r1 + 1], BIAS_BATCHES)])
    se = means.std(0, ddof=1) / math.sqrt(BIAS_BATCHES)
    rng = np.random.default_rng(14)
    draws = [np.array(r.bias) + se * rng.standard_normal(3) for _ in range(BIAS_DRAWS)]
    plain, coned = one_step_coning(r, 0.0), one_step_coning(r, 1.0 / 12.0)
    t.add('average, no offset: one-step coning (a_k + a_{k-1} x a_k / 12) - plain product', f'{coned - plain:+.4f} deg',
          f'{coned:.4f} against {plain:.4f}', '-', '-', None)
    offset = {m: r.time_offset(m) for m in ('instantaneous', 'average')}
    rows = [('average', 0.0, ('magnus6',)), ('average', offset['average'], ('magnus6',)),
            ('instantaneous', offset['instantaneous'], ('magnus6', 'magnus4', 'rk4'))]
    for model, off, methods in rows:

        def rms(m):                       # at the rest bias, then at each drawn one
            return [r.rms(r.run(m, model, off, b)) for b in [r.bias] + draws]
        ex = rms('exp')                   # once for every method of the row
        for m in methods:
            d = [e - x for e, x in zip(rms(m), ex)]
            t.add(f'{model}, offset {off * 1e3:+.2f} ms: {m} - exp', f'{d[0]:+.4f} deg',
                  f'over the drawn biases {min(d[1:]):+.4f} to {max(d[1:]):+.4f}', '-', '-', None)
    # Where the coning term points: against the error exp leaves, and against the bias a fit absorbs.
    q6, qe = r.run(DEFAULT, 'average'), r.run('exp', 'average')
    ee, c = r.error_vectors(qe), r.error_vectors(q6) - r.error_vectors(qe)
    cos = float(np.sum(ee * c) / math.sqrt(np.sum(ee * ee) * np.sum(c * c)))
    span = (r.gt_t[r.ib[-1]] - r.gt_t[r.ib[0]]) * 1e-9
    fit = np.linalg.norm(r.rms_fitted_bias(DEFAULT, 'average')[1] - r.rms_fitted_bias('exp', 'average')[1])
    t.add(f'average, no offset: {DEFAULT} - exp, the coning term against the error of exp',
          f'cosine {cos:.2f}', f'its rate {math.degrees(np.linalg.norm(c[-1])) / span:.1e} deg/s; the fitted '
          f'biases differ by {math.degrees(fit):.1e} deg/s', '-', '-', None)
    # An offset shifts every stamp alike, so the steps are those without it; only the instant
    # the state is compared at moves (q_at_stamp), for both methods. What that alone does:
    for model, off in offset.items():
        shifts = (0.0, off / 2, off, 1.5 * off)
        d = [r.rms(r.run(DEFAULT, model, s)) - r.rms(r.run('exp', model, s)) for s in shifts]
        t.add(f'{model}: {DEFAULT} - exp with the comparison moved by '
              + ', '.join(f'{-s * 1e3 + 0.0:.2f}' for s in shifts) + ' ms',
              ' '.join(f'{x:+.4f}' for x in d) + ' deg', '-', '-', '-', None)
    t.add('sampling error of the rest-period mean', ' '.join(f'{x:.1e}' for x in se) + ' rad/s', '-', '-', '-', None)
    return t


def run():
    """Return the tables."""
    return accuracy_tables() + [pattern_table(), cost_table(), realdata_table(), rest_bias_table()]
