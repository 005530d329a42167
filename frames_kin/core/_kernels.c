/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Optional compiled kernels for frames_kin.core (module frames_kin.core._kernels).
 *
 * Each kernel repeats, operation for operation, a Python/numpy path that stays in the package
 * as the fallback and as the oracle in the tests (built with -ffp-contract=off, so the scalar
 * integrator step is bit-identical to the Python one). Only the Python C API is used: arrays
 * come in through the buffer protocol, so building needs no numpy headers.
 *
 * - quat_to_matrix(q, out, tol): (N, 4) -> (N, 3, 3), like quaternion.matrix_from_quaternion.
 * - rotate_vectors(q, v, out, tol): q (x) v (x) q*, rows broadcast 1 <-> N, like rotate_vector.
 *   Both return -1, or the first row whose quaternion is non-finite or further than tol from
 *   unit norm (or whose vector is non-finite): the caller then raises through its Python checks.
 *   Batches of 32768 rows and more are split across set_threads(n) threads (rows are
 *   independent: the numbers do not depend on the split).
 * - IntegratorBase: the per-sample hot path of integrator.AttitudeIntegrator.update for a good
 *   sample in order (exp and magnus4). Everything else goes to the subclass's _update_slow.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* ---------------------------------------------------------------- batch conversions ---- */

#if defined(__GNUC__)
typedef double v2d __attribute__((vector_size(16)));
typedef long long v2i __attribute__((vector_size(16)));
#endif

static int
get_buffer(PyObject *obj, Py_buffer *view, int writable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->itemsize != 8 || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "_kernels: %s must be contiguous float64", name);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* (1 - tol)^2 <= |q|^2 <= (1 + tol)^2, i.e. |q| within tol of 1 without a sqrt; false for NaN
 * and inf. Rows at the boundary to rounding may be judged apart from the Python check, which
 * has the last word (the caller re-runs it on any flagged batch). */
static inline int
row_ok(const double *q, double lo, double hi)
{
    double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    return n2 >= lo && n2 <= hi;
}

typedef struct {
    const double *q, *v;
    double *out;
    Py_ssize_t sq, sv;       /* row strides in doubles (0 broadcasts one row) */
    double lo, hi;
} Batch;

/* Rows [a, b) of quat_to_matrix; returns 1 when every row was valid. No early exit, so the
 * loop stays branch-free; a flagged batch is searched afterwards. */
static int
q2m_rows(const Batch *B, Py_ssize_t a, Py_ssize_t b)
{
    const double *q0 = B->q;
    double *o0 = B->out;
    double lo = B->lo, hi = B->hi;
    int ok = 1;
    Py_ssize_t i = a;
#if defined(__GNUC__)
    /* two rows per vector operation; each lane is the scalar loop's IEEE arithmetic */
    v2i okv = {-1, -1};
    v2d lov = {lo, lo}, hiv = {hi, hi}, one = {1.0, 1.0}, two = {2.0, 2.0};
    for (; i + 2 <= b; i += 2) {
        const double *p = q0 + 4 * i;
        v2d w = {p[0], p[4]}, x = {p[1], p[5]}, y = {p[2], p[6]}, z = {p[3], p[7]};
        v2d n2 = w * w + x * x + y * y + z * z;
        okv &= (v2i)(n2 >= lov) & (v2i)(n2 <= hiv);
        v2d s = two / n2;
        v2d x2 = s * x, y2 = s * y, z2 = s * z;
        v2d xx = x * x2, yy = y * y2, zz = z * z2;
        v2d xy = x * y2, xz = x * z2, yz = y * z2;
        v2d wx = w * x2, wy = w * y2, wz = w * z2;
        v2d r[9] = {one - (yy + zz), xy - wz, xz + wy, xy + wz, one - (xx + zz), yz - wx,
                    xz - wy, yz + wx, one - (xx + yy)};
        double *o = o0 + 9 * i;
        for (int j = 0; j < 9; j++) {
            o[j] = r[j][0];
            o[9 + j] = r[j][1];
        }
    }
    ok = okv[0] != 0 && okv[1] != 0;
#endif
    for (; i < b; i++) {
        const double *p = q0 + 4 * i;
        double *o = o0 + 9 * i;
        ok &= row_ok(p, lo, hi);
        double w = p[0], x = p[1], y = p[2], z = p[3];
        double s = 2.0 / (w * w + x * x + y * y + z * z);
        double x2 = s * x, y2 = s * y, z2 = s * z;
        double xx = x * x2, yy = y * y2, zz = z * z2;
        double xy = x * y2, xz = x * z2, yz = y * z2;
        double wx = w * x2, wy = w * y2, wz = w * z2;
        o[0] = 1.0 - (yy + zz);
        o[1] = xy - wz;
        o[2] = xz + wy;
        o[3] = xy + wz;
        o[4] = 1.0 - (xx + zz);
        o[5] = yz - wx;
        o[6] = xz - wy;
        o[7] = yz + wx;
        o[8] = 1.0 - (xx + yy);
    }
    return ok;
}

static inline int
vec_ok(const double *v)
{
    return fabs(v[0]) + fabs(v[1]) + fabs(v[2]) < INFINITY;
}

/* Rows [a, b) of rotate_vectors: v' = v + w t + u x t, t = 2 u x v / |q|^2 */
static int
rot_rows(const Batch *B, Py_ssize_t a, Py_ssize_t b)
{
    double lo = B->lo, hi = B->hi;
    int ok = 1;
    for (Py_ssize_t i = a; i < b; i++) {
        const double *q = B->q + i * B->sq, *v = B->v + i * B->sv;
        double *o = B->out + 3 * i;
        double vx = v[0], vy = v[1], vz = v[2];
        ok &= row_ok(q, lo, hi) & vec_ok(v);
        double w = q[0], x = q[1], y = q[2], z = q[3];
        double s = 2.0 / (w * w + x * x + y * y + z * z);
        double tx = s * (y * vz - z * vy);
        double ty = s * (z * vx - x * vz);
        double tz = s * (x * vy - y * vx);
        o[0] = vx + w * tx + y * tz - z * ty;
        o[1] = vy + w * ty + z * tx - x * tz;
        o[2] = vz + w * tz + x * ty - y * tx;
    }
    return ok;
}

/* Large batches are split across up to `n_threads` threads (set_threads); rows are
 * independent, so the result does not depend on the split. */
#define MAX_THREADS 8
#define MIN_ROWS_PER_THREAD 16384
static int n_threads = 1;

typedef int (*RowsFn)(const Batch *, Py_ssize_t, Py_ssize_t);

#if defined(__unix__) || defined(__APPLE__)
#include <pthread.h>
typedef struct {
    RowsFn fn;
    const Batch *B;
    Py_ssize_t a, b;
    int ok;
} Part;

static void *
run_part(void *arg)
{
    Part *p = (Part *)arg;
    p->ok = p->fn(p->B, p->a, p->b);
    return NULL;
}
#endif

static int
for_rows(RowsFn fn, const Batch *B, Py_ssize_t n)
{
#if defined(__unix__) || defined(__APPLE__)
    Py_ssize_t k = n / MIN_ROWS_PER_THREAD;
    int nt = (int)(k < n_threads ? k : n_threads);
    if (nt > 1) {
        Part parts[MAX_THREADS];
        pthread_t tid[MAX_THREADS];
        int started[MAX_THREADS] = {0}, ok = 1;
        for (int t = 0; t < nt; t++) {
            parts[t] = (Part){fn, B, n * t / nt, n * (t + 1) / nt, 1};
            if (t > 0)
                started[t] = pthread_create(&tid[t], NULL, run_part, &parts[t]) == 0;
        }
        for (int t = 0; t < nt; t++)          /* the caller's thread takes part 0 and the rest */
            if (!started[t])
                run_part(&parts[t]);
        for (int t = 0; t < nt; t++) {
            if (started[t])
                pthread_join(tid[t], NULL);
            ok &= parts[t].ok;
        }
        return ok;
    }
#endif
    return fn(B, 0, n);
}

static PyObject *
set_threads(PyObject *mod, PyObject *arg)
{
    long n = PyLong_AsLong(arg);
    if (n == -1 && PyErr_Occurred())
        return NULL;
    n_threads = n < 1 ? 1 : n > MAX_THREADS ? MAX_THREADS : (int)n;
    return PyLong_FromLong(n_threads);
}

/* The k arrays of a kernel call (the last one written) and its tolerance: args[0..k-1], args[k].
 * On failure nothing is held. */
static int
batch_args(PyObject *const *args, Py_ssize_t nargs, int k, const char *const *names, Py_buffer *views,
           double *tol, const char *usage)
{
    if (nargs != k + 1) {
        PyErr_SetString(PyExc_TypeError, usage);
        return -1;
    }
    *tol = PyFloat_AsDouble(args[k]);
    if (*tol == -1.0 && PyErr_Occurred())
        return -1;
    for (int i = 0; i < k; i++) {
        if (get_buffer(args[i], &views[i], i == k - 1, names[i]) < 0) {
            while (i-- > 0)
                PyBuffer_Release(&views[i]);
            return -1;
        }
    }
    return 0;
}

static void
release_all(Py_buffer *views, int k)
{
    for (int i = 0; i < k; i++)
        PyBuffer_Release(&views[i]);
}

/* Runs fn over n rows without the GIL, releases the views; -1 or the first invalid row. */
static PyObject *
run_batch(RowsFn fn, Batch *B, Py_ssize_t n, double tol, Py_buffer *views, int k)
{
    Py_ssize_t bad = -1;
    B->lo = (1.0 - tol) * (1.0 - tol);
    B->hi = (1.0 + tol) * (1.0 + tol);
    Py_BEGIN_ALLOW_THREADS
    if (!for_rows(fn, B, n))
        for (bad = 0; bad < n && row_ok(B->q + bad * B->sq, B->lo, B->hi)
                      && (B->v == NULL || vec_ok(B->v + bad * B->sv)); bad++)
            ;
    Py_END_ALLOW_THREADS
    release_all(views, k);
    return PyLong_FromSsize_t(bad);
}

static PyObject *
quat_to_matrix(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[] = {"q", "out"};
    Py_buffer vw[2];
    double tol;
    if (batch_args(args, nargs, 2, names, vw, &tol, "quat_to_matrix(q, out, tol)") < 0)
        return NULL;
    Py_ssize_t n = vw[0].len / 32;
    if (vw[0].len != n * 32 || vw[1].len != n * 72) {
        release_all(vw, 2);
        PyErr_SetString(PyExc_ValueError, "quat_to_matrix: need q (N, 4) and out (N, 3, 3)");
        return NULL;
    }
    Batch B = {(const double *)vw[0].buf, NULL, (double *)vw[1].buf, 4, 0, 0.0, 0.0};
    return run_batch(q2m_rows, &B, n, tol, vw, 2);
}

static PyObject *
rotate_vectors(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *const names[] = {"q", "v", "out"};
    Py_buffer vw[3];
    double tol;
    if (batch_args(args, nargs, 3, names, vw, &tol, "rotate_vectors(q, v, out, tol)") < 0)
        return NULL;
    Py_ssize_t nq = vw[0].len / 32, nv = vw[1].len / 24, n = nq > nv ? nq : nv;
    if (vw[0].len != nq * 32 || vw[1].len != nv * 24 || (nq != n && nq != 1) || (nv != n && nv != 1)
        || vw[2].len != n * 24) {
        release_all(vw, 3);
        PyErr_SetString(PyExc_ValueError, "rotate_vectors: need q (N|1, 4), v (N|1, 3), out (N, 3)");
        return NULL;
    }
    Batch B = {(const double *)vw[0].buf, (const double *)vw[1].buf, (double *)vw[2].buf,
               nq == 1 ? 0 : 4, nv == 1 ? 0 : 3, 0.0, 0.0};
    return run_batch(rot_rows, &B, n, tol, vw, 3);
}

/* ---------------------------------------------------------------- integrator step ---- */

enum { M_EXP = 0, M_MAGNUS4 = 1, M_OTHER = 2 };

typedef struct {
    PyObject_HEAD
    double q[4];
    double bias[3];
    double last_dt;
    double max_rate;
    double max_dt_ns;
    long long stamp_ns;
    int has_stamp;
    int initialized;
    int fast;
    int method;
    PyObject *method_name;
    PyObject *hist;          /* list of (t_s, wx, wy, wz) */
    PyObject *counts;        /* dict reason -> int */
} Base;

static PyObject *s_accepted, *s_update_slow, *s_step, *s_exp, *s_magnus4, *s_rates_valid, *s_accel;

/* integrator._q_times_exp: q (x) exp(r), renormalised; quaternion.exp_coefficients inlined */
static void
q_times_exp(double *q, double rx, double ry, double rz)
{
    double t2 = rx * rx + ry * ry + rz * rz, c, s;
    if (t2 < 1e-8) {
        c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
        s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
    } else {
        double t = sqrt(t2);
        c = cos(0.5 * t);
        s = sin(0.5 * t) / t;
    }
    double bx = s * rx, by = s * ry, bz = s * rz;
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double nw = w * c - x * bx - y * by - z * bz;
    double nx = w * bx + x * c + y * bz - z * by;
    double ny = w * by - x * bz + y * c + z * bx;
    double nz = w * bz + x * by - y * bx + z * c;
    double n = 1.0 / sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
    q[0] = nw * n;
    q[1] = nx * n;
    q[2] = ny * n;
    q[3] = nz * n;
}

/* integrator._magnus_cubic: h[k] = (t, wx, wy, wz) of the 4 nodes, oldest first */
static void
magnus_cubic(double h4[4][4], double *phi)
{
    double tm = h4[0][0], dx = h4[0][1], dy = h4[0][2], dz = h4[0][3];
    double t0 = h4[1][0], cx = h4[1][1], cy = h4[1][2], cz = h4[1][3];
    double t1 = h4[2][0], ax = h4[2][1], ay = h4[2][2], az = h4[2][3];
    double t2 = h4[3][0], bx = h4[3][1], by = h4[3][2], bz = h4[3][3];
    double h = t2 - t1, u1 = t0 - t1, u0 = tm - t1;
    double ih = 1.0 / h, r02 = 1.0 / (u1 - h), iu1 = 1.0 / u1, r23 = 1.0 / (u0 - u1);
    double r13 = 1.0 / (u0 - h), iu0 = 1.0 / u0;
    double d1x = (bx - ax) * ih, d1y = (by - ay) * ih, d1z = (bz - az) * ih;
    double ex = (cx - bx) * r02, ey = (cy - by) * r02, ez = (cz - bz) * r02;
    double f2x = (ex - d1x) * iu1, f2y = (ey - d1y) * iu1, f2z = (ez - d1z) * iu1;
    double f3x = (((dx - cx) * r23 - ex) * r13 - f2x) * iu0;
    double f3y = (((dy - cy) * r23 - ey) * r13 - f2y) * iu0;
    double f3z = (((dz - cz) * r23 - ez) * r13 - f2z) * iu0;
    double hh = h * h, h3 = hh * h, h4_ = h3 * h, k1 = h * u1, k2 = -(h + u1);
    double C0x = ax * h, C0y = ay * h, C0z = az * h;
    double C1x = (d1x - h * f2x + k1 * f3x) * hh, C1y = (d1y - h * f2y + k1 * f3y) * hh;
    double C1z = (d1z - h * f2z + k1 * f3z) * hh;
    double C2x = (f2x + k2 * f3x) * h3, C2y = (f2y + k2 * f3y) * h3, C2z = (f2z + k2 * f3z) * h3;
    double C3x = f3x * h4_, C3y = f3y * h4_, C3z = f3z * h4_;
    double Ax = (C1x + C2x) / 12.0 + 0.075 * C3x;
    double Ay = (C1y + C2y) / 12.0 + 0.075 * C3y;
    double Az = (C1z + C2z) / 12.0 + 0.075 * C3z;
    double Bx = C2x / 60.0 + C3x / 48.0, By = C2y / 60.0 + C3y / 48.0, Bz = C2z / 60.0 + C3z / 48.0;
    double k = 1.0 / 168.0;
    phi[0] = C0x + C1x / 2.0 + C2x / 3.0 + C3x / 4.0 + C0y * Az - C0z * Ay + C1y * Bz - C1z * By
             + k * (C2y * C3z - C2z * C3y);
    phi[1] = C0y + C1y / 2.0 + C2y / 3.0 + C3y / 4.0 + C0z * Ax - C0x * Az + C1z * Bx - C1x * Bz
             + k * (C2z * C3x - C2x * C3z);
    phi[2] = C0z + C1z / 2.0 + C2z / 3.0 + C3z / 4.0 + C0x * Ay - C0y * Ax + C1x * By - C1y * Bx
             + k * (C2x * C3y - C2y * C3x);
}

static int
node_values(PyObject *node, double *out)
{
    if (!PyTuple_CheckExact(node) || PyTuple_GET_SIZE(node) != 4)
        return -1;
    for (int i = 0; i < 4; i++) {
        PyObject *o = PyTuple_GET_ITEM(node, i);
        if (!PyFloat_CheckExact(o))
            return -1;
        out[i] = PyFloat_AS_DOUBLE(o);
    }
    return 0;
}

static PyObject *
make_node(double t, double wx, double wy, double wz)
{
    return Py_BuildValue("(dddd)", t, wx, wy, wz);
}

static int
bump_accepted(Base *self)
{
    if (self->counts == NULL || !PyDict_CheckExact(self->counts))
        return 0;
    PyObject *old = PyDict_GetItemWithError(self->counts, s_accepted);
    if (old == NULL)
        return PyErr_Occurred() ? -1 : 0;
    PyObject *one = PyLong_FromLong(1);
    PyObject *nv = one ? PyNumber_Add(old, one) : NULL;
    Py_XDECREF(one);
    if (nv == NULL)
        return -1;
    int r = PyDict_SetItem(self->counts, s_accepted, nv);
    Py_DECREF(nv);
    return r;
}

/* 1: accepted on the hot path; 0: not a hot-path sample (nothing changed); -1: error */
static int
hot_step(Base *self, PyObject *stamp_obj, PyObject *rate)
{
    if (!self->has_stamp || !self->fast || !self->initialized || self->method == M_OTHER)
        return 0;
    if (!PyLong_CheckExact(stamp_obj))
        return 0;
    int overflow = 0;
    long long stamp = PyLong_AsLongLongAndOverflow(stamp_obj, &overflow);
    if (overflow || (stamp == -1 && PyErr_Occurred())) {
        PyErr_Clear();
        return 0;
    }
    PyObject **items;
    if (PyTuple_CheckExact(rate) && PyTuple_GET_SIZE(rate) == 3)
        items = &PyTuple_GET_ITEM(rate, 0);
    else if (PyList_CheckExact(rate) && PyList_GET_SIZE(rate) == 3)
        items = &PyList_GET_ITEM(rate, 0);
    else
        return 0;
    double w[3];
    for (int i = 0; i < 3; i++) {
        if (!PyFloat_Check(items[i]))      /* ints and the rest: the Python path */
            return 0;
        w[i] = PyFloat_AS_DOUBLE(items[i]);
    }
    /* Accepted stamps are > 0, so with last > 0 and stamp > last the difference cannot
     * overflow; anything else (never a hot sample) goes to Python's arbitrary-size ints. */
    if (self->stamp_ns <= 0 || stamp <= self->stamp_ns)
        return 0;
    long long d = stamp - self->stamp_ns;
    double mr = self->max_rate;
    if (!((double)d <= self->max_dt_ns && -mr <= w[0] && w[0] <= mr && -mr <= w[1]
          && w[1] <= mr && -mr <= w[2] && w[2] <= mr))
        return 0;
    PyObject *hist = self->hist;
    if (hist == NULL || !PyList_CheckExact(hist) || PyList_GET_SIZE(hist) < 1)
        return 0;
    double wx = w[0] - self->bias[0], wy = w[1] - self->bias[1], wz = w[2] - self->bias[2];
    double dt = (double)d * 1e-9;
    double t = (double)stamp * 1e-9;
    Py_ssize_t len = PyList_GET_SIZE(hist);
    if (self->method == M_EXP) {
        double prev[4];
        if (node_values(PyList_GET_ITEM(hist, len - 1), prev) < 0)
            return 0;
        PyObject *node = make_node(t, wx, wy, wz);
        if (node == NULL || PyList_SetItem(hist, len - 1, node) < 0)   /* steals node */
            return -1;
        q_times_exp(self->q, prev[1] * dt, prev[2] * dt, prev[3] * dt);
    } else if (len >= 4) {
        double h4[4][4];
        for (int k = 0; k < 3; k++)
            if (node_values(PyList_GET_ITEM(hist, len - 3 + k), h4[k]) < 0)
                return 0;
        h4[3][0] = t;
        h4[3][1] = wx;
        h4[3][2] = wy;
        h4[3][3] = wz;
        PyObject *node = make_node(t, wx, wy, wz);
        if (node == NULL)
            return -1;
        int r = PyList_Append(hist, node);
        Py_DECREF(node);
        if (r < 0 || PySequence_DelSlice(hist, 0, PyList_GET_SIZE(hist) - 4) < 0)
            return -1;
        double phi[3];
        magnus_cubic(h4, phi);
        q_times_exp(self->q, phi[0], phi[1], phi[2]);
    } else {
        /* magnus4 start-up (fewer than four nodes): the Python step */
        PyObject *a1 = PyFloat_FromDouble(dt), *a2 = PyFloat_FromDouble(wx);
        PyObject *a3 = PyFloat_FromDouble(wy), *a4 = PyFloat_FromDouble(wz), *r = NULL;
        if (a1 && a2 && a3 && a4)
            r = PyObject_CallMethodObjArgs((PyObject *)self, s_step, stamp_obj, a1, a2, a3, a4, NULL);
        Py_XDECREF(a1);
        Py_XDECREF(a2);
        Py_XDECREF(a3);
        Py_XDECREF(a4);
        if (r == NULL)
            return -1;
        Py_DECREF(r);
    }
    self->stamp_ns = stamp;
    self->last_dt = dt;
    if (bump_accepted(self) < 0)
        return -1;
    return 1;
}

static PyObject *
Base_update(Base *self, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    int hot = nargs >= 2 && nargs <= 4;
    if (hot && nargs == 4 && args[3] != Py_True)
        hot = 0;
    if (hot && kwnames != NULL) {
        for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(kwnames); i++) {
            PyObject *k = PyTuple_GET_ITEM(kwnames, i);
            if (PyUnicode_Compare(k, s_rates_valid) == 0) {
                if (nargs == 4 || args[nargs + i] != Py_True)
                    hot = 0;
            } else if (PyUnicode_Compare(k, s_accel) != 0 || nargs >= 3) {
                hot = 0;
            }
        }
    }
    if (hot) {
        int r = hot_step(self, args[0], args[1]);
        if (r < 0)
            return NULL;
        if (r > 0) {
            Py_INCREF(s_accepted);
            return s_accepted;
        }
    }
    /* everything else: the full classification in Python */
    PyObject *stack[6];
    Py_ssize_t nk = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    if (nargs + nk > 5) {
        PyErr_SetString(PyExc_TypeError, "update() takes at most 4 arguments");
        return NULL;
    }
    stack[0] = (PyObject *)self;
    for (Py_ssize_t i = 0; i < nargs + nk; i++)
        stack[i + 1] = args[i];
    return PyObject_VectorcallMethod(s_update_slow, stack, nargs + 1, kwnames);
}

static PyObject *
Base_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    Base *self = (Base *)type->tp_alloc(type, 0);
    if (self == NULL)
        return NULL;
    self->q[0] = 1.0;
    self->max_rate = INFINITY;
    self->max_dt_ns = INFINITY;
    self->method = M_OTHER;
    return (PyObject *)self;
}

static int
Base_traverse(Base *self, visitproc visit, void *arg)
{
    Py_VISIT(self->method_name);
    Py_VISIT(self->hist);
    Py_VISIT(self->counts);
    Py_VISIT(Py_TYPE(self));
    return 0;
}

static int
Base_clear(Base *self)
{
    Py_CLEAR(self->method_name);
    Py_CLEAR(self->hist);
    Py_CLEAR(self->counts);
    return 0;
}

static void
Base_dealloc(Base *self)
{
    PyTypeObject *tp = Py_TYPE(self);
    PyObject_GC_UnTrack(self);
    Base_clear(self);
    tp->tp_free((PyObject *)self);
    Py_DECREF(tp);
}

static int
read_doubles(PyObject *value, double *out, Py_ssize_t n, const char *name)
{
    if (value == NULL) {
        PyErr_Format(PyExc_AttributeError, "cannot delete %s", name);
        return -1;
    }
    PyObject *seq = PySequence_Fast(value, name);
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "%s must have %zd numbers", name, n);
        return -1;
    }
    double tmp[4];
    for (Py_ssize_t i = 0; i < n; i++) {
        tmp[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (tmp[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    memcpy(out, tmp, n * sizeof(double));
    return 0;
}

static PyObject *
get_q(Base *self, void *c)
{
    return Py_BuildValue("(dddd)", self->q[0], self->q[1], self->q[2], self->q[3]);
}

static int
set_q(Base *self, PyObject *v, void *c)
{
    return read_doubles(v, self->q, 4, "q");
}

static PyObject *
get_bias(Base *self, void *c)
{
    return Py_BuildValue("(ddd)", self->bias[0], self->bias[1], self->bias[2]);
}

static int
set_bias(Base *self, PyObject *v, void *c)
{
    return read_doubles(v, self->bias, 3, "bias");
}

static PyObject *
get_stamp(Base *self, void *c)
{
    if (!self->has_stamp)
        Py_RETURN_NONE;
    return PyLong_FromLongLong(self->stamp_ns);
}

static int
set_stamp(Base *self, PyObject *v, void *c)
{
    if (v == NULL || v == Py_None) {
        self->has_stamp = 0;
        return 0;
    }
    long long s = PyLong_AsLongLong(v);
    if (s == -1 && PyErr_Occurred())
        return -1;
    self->stamp_ns = s;
    self->has_stamp = 1;
    return 0;
}

static PyObject *
get_flag(Base *self, void *c)
{
    return PyBool_FromLong(c ? self->fast : self->initialized);
}

static int
set_flag(Base *self, PyObject *v, void *c)
{
    int b = v ? PyObject_IsTrue(v) : 0;
    if (b < 0)
        return -1;
    if (c)
        self->fast = b;
    else
        self->initialized = b;
    return 0;
}

static PyObject *
get_method(Base *self, void *c)
{
    if (self->method_name == NULL)
        Py_RETURN_NONE;
    Py_INCREF(self->method_name);
    return self->method_name;
}

static int
set_method(Base *self, PyObject *v, void *c)
{
    if (v == NULL || !PyUnicode_Check(v)) {
        PyErr_SetString(PyExc_TypeError, "_method must be a str");
        return -1;
    }
    self->method = PyUnicode_Compare(v, s_exp) == 0 ? M_EXP
                   : PyUnicode_Compare(v, s_magnus4) == 0 ? M_MAGNUS4 : M_OTHER;
    Py_INCREF(v);
    Py_XSETREF(self->method_name, v);
    return 0;
}

static PyGetSetDef Base_getset[] = {
    {"q", (getter)get_q, (setter)set_q, "attitude q_frd_ned (w, x, y, z)", NULL},
    {"bias", (getter)get_bias, (setter)set_bias, "gyro bias (x, y, z) rad/s", NULL},
    {"stamp_ns", (getter)get_stamp, (setter)set_stamp, "stamp of the last accepted sample, ns", NULL},
    {"initialized", (getter)get_flag, (setter)set_flag, "rest period over", NULL},
    {"_fast", (getter)get_flag, (setter)set_flag, "hot path allowed", (void *)1},
    {"_method", (getter)get_method, (setter)set_method, "method name", NULL},
    {NULL}
};

static PyMemberDef Base_members[] = {
    {"last_dt", T_DOUBLE, offsetof(Base, last_dt), 0, "dt of the last step, s"},
    {"_max_rate", T_DOUBLE, offsetof(Base, max_rate), 0, NULL},
    {"_max_dt_ns", T_DOUBLE, offsetof(Base, max_dt_ns), 0, NULL},
    {"_hist", T_OBJECT, offsetof(Base, hist), 0, NULL},
    {"counts", T_OBJECT, offsetof(Base, counts), 0, NULL},
    {NULL}
};

static PyMethodDef Base_methods[] = {
    {"update", (PyCFunction)(void (*)(void))Base_update, METH_FASTCALL | METH_KEYWORDS,
     "update(stamp_ns, rate, accel=None, rates_valid=True): see AttitudeIntegrator.update"},
    {NULL}
};

static PyType_Slot Base_slots[] = {
    {Py_tp_new, Base_new},
    {Py_tp_dealloc, Base_dealloc},
    {Py_tp_traverse, Base_traverse},
    {Py_tp_clear, Base_clear},
    {Py_tp_getset, Base_getset},
    {Py_tp_members, Base_members},
    {Py_tp_methods, Base_methods},
    {Py_tp_doc, "Compiled hot path of AttitudeIntegrator.update (frames_kin.core.integrator)."},
    {0, NULL}
};

static PyType_Spec Base_spec = {
    "frames_kin.core._kernels.IntegratorBase", sizeof(Base), 0,
    Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_HAVE_GC, Base_slots
};

/* ---------------------------------------------------------------- module ---- */

static PyMethodDef module_methods[] = {
    {"quat_to_matrix", (PyCFunction)(void (*)(void))quat_to_matrix, METH_FASTCALL,
     "quat_to_matrix(q, out, tol) -> -1 or the first bad row"},
    {"rotate_vectors", (PyCFunction)(void (*)(void))rotate_vectors, METH_FASTCALL,
     "rotate_vectors(q, v, out, tol) -> -1 or the first bad row"},
    {"set_threads", (PyCFunction)set_threads, METH_O,
     "set_threads(n) -> n: threads a large batch is split across (1..8)"},
    {NULL}
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_kernels", "Compiled kernels of frames_kin.core (optional).", -1,
    module_methods, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC
PyInit__kernels(void)
{
    PyObject *m = PyModule_Create(&module_def);
    if (m == NULL)
        return NULL;
#define INTERN(var, text) if ((var = PyUnicode_InternFromString(text)) == NULL) return NULL
    INTERN(s_accepted, "accepted");
    INTERN(s_update_slow, "_update_slow");
    INTERN(s_step, "_step");
    INTERN(s_exp, "exp");
    INTERN(s_magnus4, "magnus4");
    INTERN(s_rates_valid, "rates_valid");
    INTERN(s_accel, "accel");
#undef INTERN
    PyObject *base = PyType_FromSpec(&Base_spec);
    if (base == NULL || PyModule_AddObject(m, "IntegratorBase", base) < 0) {
        Py_XDECREF(base);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
