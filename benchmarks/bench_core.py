# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 3: per-call cost of the scalar conversions against scipy, transforms3d and a bare
inline formula, and the batch paths against scipy's batch."""
import math

import numpy as np

from common import ms, per_call, per_run, scaled, Table, us
from frames_kin.core.geometry import euler as E, quaternion as Q


def inline_q2m(q):
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def inline_m2e(R):
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R
    return math.atan2(m21, m22), -math.asin(m20), math.atan2(m10, m00)


def inline_e2q(r, p, y):
    cr, sr, cp, sp, cy, sy = (math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2),
                              math.cos(y / 2), math.sin(y / 2))
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def inline_rot(q, v):
    w, x, y, z = q
    vx, vy, vz = v
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz, vz + w * tz + x * ty - y * tx)


def run():
    """Return the tables."""
    from scipy.spatial.transform import Rotation
    import transforms3d.euler as t3e
    import transforms3d.quaternions as t3q
    q = Q.normalize((0.8, 0.2, -0.3, 0.45))
    R = Q.matrix_from_quaternion(q)
    Rn = np.array(R)
    qn = np.array(q)
    xyzw = np.roll(qn, -1)
    v = (0.3, -1.2, 2.0)
    rpy = E.euler321_from_quaternion(q)
    n = 20000
    t = Table('Core conversions, per call (issue 3)',
              'Scalar paths take tuples; "inline" is the bare formula in a plain function, the floor. '
              'Targets: ours within 1.5x of inline and at least 5x faster than scipy per call.')
    cases = [
        ('quaternion -> DCM', lambda: Q.matrix_from_quaternion(q), lambda: inline_q2m(q),
         lambda: Rotation.from_quat(xyzw).as_matrix(), lambda: t3q.quat2mat(qn)),
        ('DCM -> Euler 3-2-1', lambda: E.euler321_from_matrix(R), lambda: inline_m2e(R),
         lambda: Rotation.from_matrix(Rn).as_euler('ZYX'), lambda: t3e.mat2euler(Rn, 'rzyx')),
        ('Euler 3-2-1 -> quaternion', lambda: E.quaternion_from_euler321(*rpy), lambda: inline_e2q(*rpy),
         lambda: Rotation.from_euler('ZYX', rpy[::-1]).as_quat(),
         lambda: t3e.euler2quat(rpy[2], rpy[1], rpy[0], 'rzyx')),
        ('rotate a vector', lambda: Q.rotate_vector(q, v), lambda: inline_rot(q, v),
         lambda: Rotation.from_quat(xyzw).apply(v), lambda: t3q.rotate_vector(v, qn)),
    ]
    for name, ours, inline, sp, t3 in cases:
        o, i, s, x = (per_call(f, n if f is not sp else n // 10) for f in (ours, inline, sp, t3))
        t.add(f'{name}: vs inline', us(o), f'inline {us(i)}', f'{o[0] / i[0]:.2f}x', '<= 1.5x',
              o[0] / i[0] <= 1.5)
        t.add(f'{name}: vs scipy', us(o), f'scipy {us(s)}', f'{s[0] / o[0]:.1f}x faster', '>= 5x',
              s[0] / o[0] >= 5)
        t.add(f'{name}: vs transforms3d', us(o), f'transforms3d {us(x)}', f'{x[0] / o[0]:.1f}x faster',
              '-', None)
    from frames_kin.core._native import kernels, threads
    b = Table('Core conversions, batch of 100 000 (issue 3)',
              "Target: at least as fast as scipy's batch. Ours take raw (N, 4) quaternion arrays and validate "
              'them (finite, unit norm within 1e-3); the scipy peer is the method on a Rotation built beforehand. '
              + (f'frames_kin splits quaternion -> DCM and rotate vectors across {threads} threads here '
                 '(compiled kernels; scipy uses one); the "1 thread" rows show the kernels alone.'
                 if kernels is not None else 'The compiled kernels are not built: numpy paths.'))
    rots = Rotation.random(100000, random_state=1)
    qs = np.roll(rots.as_quat(), 1, axis=1)
    Rs = rots.as_matrix()
    vs = np.random.default_rng(1).normal(size=(100000, 3))
    eul = rots.as_euler('ZYX')
    bcases = [('quaternion -> DCM', lambda: Q.matrix_from_quaternion(qs), lambda: rots.as_matrix()),
              ('quaternion -> DCM, scipy from_quat included',
               lambda: Q.matrix_from_quaternion(qs), lambda: Rotation.from_quat(qs, scalar_first=True).as_matrix()),
              ('DCM -> Euler 3-2-1', lambda: E.euler_from_matrix(Rs, 'ZYX'),
               lambda: Rotation.from_matrix(Rs).as_euler('ZYX')),
              ('Euler 3-2-1 -> quaternion', lambda: E.quaternion_from_euler(eul, 'ZYX'),
               lambda: Rotation.from_euler('ZYX', eul).as_quat()),
              ('rotate vectors', lambda: Q.rotate_vector(qs, vs), lambda: rots.apply(vs))]
    for name, ours, sp in bcases:
        o, s = per_run(ours), per_run(sp)
        b.add(name, ms(o), f'scipy {ms(s)}', f'{s[0] / o[0]:.2f}x', '>= 1x',
              s[0] / o[0] >= 1.0)
    if kernels is not None and threads > 1:
        try:
            kernels.set_threads(1)
            for name, ours, sp in (bcases[0], bcases[-1]):
                o, s = per_run(ours), per_run(sp)
                b.add(f'{name}, 1 thread', ms(o), f'scipy {ms(s)}', f'{s[0] / o[0]:.2f}x', '-', None)
        finally:
            kernels.set_threads(threads)
    c = Table('Computational considerations of seed 001 (issue 3)')
    from frames_kin.core.geometry import dcm
    Ms = [np.array(Q.matrix_from_quaternion(Q.normalize(tuple(x))))
          for x in np.random.default_rng(2).normal(size=(3, 4))]
    p = np.array([1.0, 2.0, 3.0])
    a = per_call(lambda: Ms[0] @ (Ms[1] @ (Ms[2] @ p)), n)
    m = per_call(lambda: (Ms[0] @ Ms[1] @ Ms[2]) @ p, n)
    c.add('3 rotations on one vector: right to left (27 mul) vs product first (63 mul)', us(a), us(m),
          f'{m[0] / a[0]:.2f}x', '-', None)
    pts = np.random.default_rng(3).normal(size=(10000, 3))
    once = per_run(lambda: pts @ (Ms[0] @ Ms[1] @ Ms[2]).T)
    each = per_run(lambda: [Ms[0] @ (Ms[1] @ (Ms[2] @ x)) for x in pts[:1000]])
    c.add('10 000 points: compose once then apply vs chain per point (per point)', us(scaled(once, 1e-4)),
          us(scaled(each, 1e-3)), f'{each[0] / 1000 / (once[0] / 10000):.0f}x', '-', None)
    c24 = per_call(lambda: dcm.compose_24(Ms[0], Ms[1]), n // 4)
    c27 = per_call(lambda: dcm.compose(Ms[0], Ms[1]), n // 4)
    c.add('product of two DCMs: 24-multiplication form vs checked matmul', us(c24), us(c27),
          f'{c27[0] / c24[0]:.2f}x', '-', None)
    return [t, b, c]
