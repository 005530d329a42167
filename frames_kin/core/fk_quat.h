/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Quaternion primitives of the kernels, (w, x, y, z). Each keeps the order of operations of
 * its Python twin, which with -ffp-contract=off makes the results the Python ones bit for bit.
 * Every one reads all its inputs before it writes, so out may alias an input.
 */
#ifndef FRAMES_KIN_FK_QUAT_H
#define FRAMES_KIN_FK_QUAT_H

#include <math.h>

#if defined(__GNUC__)
#define FK_INLINE static inline __attribute__((always_inline))
#else
#define FK_INLINE static inline
#endif

/* p (x) q: quaternion.multiply_tuples */
FK_INLINE void
fk_qmul(const double *p, const double *q, double *out)
{
    double pw = p[0], px = p[1], py = p[2], pz = p[3], qw = q[0], qx = q[1], qy = q[2], qz = q[3];
    out[0] = pw * qw - px * qx - py * qy - pz * qz;
    out[1] = pw * qx + px * qw + py * qz - pz * qy;
    out[2] = pw * qy - px * qz + py * qw + pz * qx;
    out[3] = pw * qz + px * qy - py * qx + pz * qw;
}

/* v rotated by the unit quaternion q: v + w t + u x t with t = 2 u x v (quaternion.rotate_tuple) */
FK_INLINE void
fk_qrotate(const double *q, const double *v, double *out)
{
    double w = q[0], x = q[1], y = q[2], z = q[3], vx = v[0], vy = v[1], vz = v[2];
    double tx = 2.0 * (y * vz - z * vy), ty = 2.0 * (z * vx - x * vz), tz = 2.0 * (x * vy - y * vx);
    out[0] = vx + w * tx + y * tz - z * ty;
    out[1] = vy + w * ty + z * tx - x * tz;
    out[2] = vz + w * tz + x * ty - y * tx;
}

/* the rows of R(q) of a unit quaternion, flattened (aiding._matrix) */
FK_INLINE void
fk_qmatrix(const double *q, double *r)
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0] = 1.0 - 2.0 * (y * y + z * z);
    r[1] = 2.0 * (x * y - w * z);
    r[2] = 2.0 * (x * z + w * y);
    r[3] = 2.0 * (x * y + w * z);
    r[4] = 1.0 - 2.0 * (x * x + z * z);
    r[5] = 2.0 * (y * z - w * x);
    r[6] = 2.0 * (x * z - w * y);
    r[7] = 2.0 * (y * z + w * x);
    r[8] = 1.0 - 2.0 * (x * x + y * y);
}

/* q (x) exp(r) renormalised, in place: integrator._q_times_exp with quaternion.exp_coefficients
 * inlined */
static inline void
fk_q_times_exp(double *q, double rx, double ry, double rz)
{
    double t2 = rx * rx + ry * ry + rz * rz, b[4], s;
    if (t2 < 1e-8) {
        b[0] = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
        s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
    } else {
        double t = sqrt(t2);
        b[0] = cos(0.5 * t);
        s = sin(0.5 * t) / t;
    }
    b[1] = s * rx;
    b[2] = s * ry;
    b[3] = s * rz;
    fk_qmul(q, b, q);
    double n = 1.0 / sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    q[0] *= n;
    q[1] *= n;
    q[2] *= n;
    q[3] *= n;
}

#endif
