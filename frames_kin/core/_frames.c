/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * frame_apply of frames_kin.core._kernels: frame_tree._frame_apply, one lookup through a tree's
 * edge, the same operations in the same order (bit for bit).
 */
#include "_frames.h"

#include "fk_args.h"
#include "fk_quat.h"

/* n doubles of a sequence into out; -1 with an exception set */
static int
get_doubles(PyObject *seq, double *out, Py_ssize_t n)
{
    return fk_doubles(seq, out, n, "a sequence of numbers is needed", "%zd numbers are needed");
}

static PyObject *
tuple3(double x, double y, double z)
{
    return Py_BuildValue("(ddd)", x, y, z);
}

/* frame_tree._frame_apply, the same operations in the same order (bit for bit) */
PyObject *
fk_frame_apply(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "frame_apply(consts, sample, inv, kind, vec, pt)");
        return NULL;
    }
    double c[32], dq[4], dp[3], dwc[3], dv[3], vec[3] = {0, 0, 0}, pt[3] = {0, 0, 0};
    if (get_doubles(args[0], c, 32) < 0)
        return NULL;
    PyObject *sf = PySequence_Fast(args[1], "the sample is (stamp, q, p, w, v)");
    if (sf == NULL)
        return NULL;
    if (PySequence_Fast_GET_SIZE(sf) != 5) {
        Py_DECREF(sf);
        PyErr_SetString(PyExc_ValueError, "the sample is (stamp, q, p, w, v)");
        return NULL;
    }
    PyObject **si = PySequence_Fast_ITEMS(sf);
    int bad = get_doubles(si[1], dq, 4) < 0 || get_doubles(si[2], dp, 3) < 0 ||
              get_doubles(si[3], dwc, 3) < 0 || get_doubles(si[4], dv, 3) < 0;
    Py_DECREF(sf);
    if (bad)
        return NULL;
    int inv = PyObject_IsTrue(args[2]);
    long kind = PyLong_AsLong(args[3]);
    if (inv < 0 || (kind == -1 && PyErr_Occurred()))
        return NULL;
    if (kind != 3 && get_doubles(args[4], vec, 3) < 0)
        return NULL;
    if (kind == 2 && get_doubles(args[5], pt, 3) < 0)
        return NULL;
    double o[3];
    if (inv) {
        double wp[3];
        fk_qrotate(dq, dwc, wp);                                  /* w of D in its parent's axes */
        double px = dp[0], py = dp[1], pz = dp[2];
        double u[3] = {dv[0] - (wp[1] * pz - wp[2] * py), dv[1] - (wp[2] * px - wp[0] * pz),
                       dv[2] - (wp[0] * py - wp[1] * px)};
        dq[1] = -dq[1];
        dq[2] = -dq[2];
        dq[3] = -dq[3];
        fk_qrotate(dq, dp, o);
        dp[0] = -o[0];
        dp[1] = -o[1];
        dp[2] = -o[2];
        fk_qrotate(dq, u, o);
        dv[0] = -o[0];
        dv[1] = -o[1];
        dv[2] = -o[2];
        dwc[0] = -wp[0];
        dwc[1] = -wp[1];
        dwc[2] = -wp[2];
    }
    double lpx = c[8], lpy = c[9], lpz = c[10], rpx = c[11], rpy = c[12], rpz = c[13];
    double a = c[14], b = c[15], c_ = c[16], d = c[17], e = c[18], f = c[19], g = c[20], h = c[21],
           k = c[22];
    double ra = c[23], rb = c[24], rc = c[25], rd = c[26], re = c[27], rf = c[28], rg = c[29],
           rh = c[30], rk = c[31];
    double q[4] = {0, 0, 0, 0}, y[3];
    if (kind == 3) {
        double m[4];
        fk_qmul(c, dq, m);          /* consts 0-3 and 4-7: the left and right quaternions */
        fk_qmul(m, c + 4, q);
        y[0] = rpx;
        y[1] = rpy;
        y[2] = rpz;
    } else if (kind == 1) {
        y[0] = ra * vec[0] + rb * vec[1] + rc * vec[2] + rpx;
        y[1] = rd * vec[0] + re * vec[1] + rf * vec[2] + rpy;
        y[2] = rg * vec[0] + rh * vec[1] + rk * vec[2] + rpz;
    } else {
        y[0] = ra * vec[0] + rb * vec[1] + rc * vec[2];
        y[1] = rd * vec[0] + re * vec[1] + rf * vec[2];
        y[2] = rg * vec[0] + rh * vec[1] + rk * vec[2];
    }
    fk_qrotate(dq, y, o);
    double zx = o[0], zy = o[1], zz = o[2];
    if (kind == 0)
        return tuple3(a * zx + b * zy + c_ * zz, d * zx + e * zy + f * zz, g * zx + h * zy + k * zz);
    if (kind == 1) {
        zx = zx + dp[0];
        zy = zy + dp[1];
        zz = zz + dp[2];
        return tuple3(a * zx + b * zy + c_ * zz + lpx, d * zx + e * zy + f * zz + lpy,
                      g * zx + h * zy + k * zz + lpz);
    }
    fk_qrotate(dq, dwc, o);                                       /* w of D in its parent's axes */
    double wpx = o[0], wpy = o[1], wpz = o[2];
    if (kind == 3) {
        double px = zx + dp[0], py = zy + dp[1], pz = zz + dp[2];
        double ux = dv[0] + wpy * zz - wpz * zy;
        double uy = dv[1] + wpz * zx - wpx * zz;
        double uz = dv[2] + wpx * zy - wpy * zx;
        return Py_BuildValue("((dddd)(ddd)(ddd)(ddd))", q[0], q[1], q[2], q[3],
                             a * px + b * py + c_ * pz + lpx, d * px + e * py + f * pz + lpy,
                             g * px + h * py + k * pz + lpz,
                             a * wpx + b * wpy + c_ * wpz, d * wpx + e * wpy + f * wpz,
                             g * wpx + h * wpy + k * wpz,
                             a * ux + b * uy + c_ * uz, d * ux + e * uy + f * uz, g * ux + h * uy + k * uz);
    }
    y[0] = ra * pt[0] + rb * pt[1] + rc * pt[2] + rpx;
    y[1] = rd * pt[0] + re * pt[1] + rf * pt[2] + rpy;
    y[2] = rg * pt[0] + rh * pt[1] + rk * pt[2] + rpz;
    fk_qrotate(dq, y, o);
    double sx = o[0], sy = o[1], sz = o[2];
    double ux = dv[0] + wpy * sz - wpz * sy + zx;
    double uy = dv[1] + wpz * sx - wpx * sz + zy;
    double uz = dv[2] + wpx * sy - wpy * sx + zz;
    return tuple3(a * ux + b * uy + c_ * uz, d * ux + e * uy + f * uz, g * ux + h * uy + k * uz);
}
