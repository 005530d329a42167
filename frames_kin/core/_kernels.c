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
 *   sample in order (exp, magnus4, magnus6; both rate models; magnus.py repeated step for
 *   step), and _run_batch, the loop of AttitudeIntegrator.run. Everything else goes to the
 *   subclass's _update_slow.
 * - frame_apply: frame_tree._frame_apply, one lookup through a tree's edge.
 * - filter_batch (in _filter.c): the loop of core.batch.filter_run over aiding.AttitudeFilter.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "_kernels.h"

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

/* enum M_*, MAX_NODES and the Base struct are in _kernels.h (the filter kernel uses them) */

PyObject *fk_base_type = NULL;
static PyObject *s_accepted, *s_update_slow, *s_step, *s_exp, *s_magnus4, *s_magnus6, *s_rates_valid,
    *s_accel;
/* magnus.GAUSS_POINTS and the step constants, computed as the Python module does */
static double GP2[2], GP3[3], K2, K3A, K3B;
/* magnus.SPACING_RATIO */
#define RATIO4 0.25
#define RATIO6 0.7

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

/* magnus.usable_window on the n nodes nd (oldest first) */
static int
usable_window(double (*nd)[4], int n, int k, int avg)
{
    int lo = avg ? 1 : 2;
    int cap = avg ? n - 1 : n;
    int kk = k < cap ? k : cap;
    while (kk > lo) {
        int m = avg ? kk + 1 : kk;
        double t_new = nd[n - 1][0];
        double d_min = t_new - nd[n - 2][0], d_max = d_min;
        for (int j = n - 2; j > n - m; j--) {
            double d = nd[j][0] - nd[j - 1][0];
            if (d < d_min)
                d_min = d;
            else if (d > d_max)
                d_max = d;
        }
        if (d_min >= (kk >= 5 ? RATIO6 : RATIO4) * d_max)
            return kk;
        kk--;
    }
    return lo;
}

/* magnus._magnus4 / _magnus6 on the rates at the Gauss points */
static void
magnus4(double h, const double *a, const double *b, double *phi)
{
    double hh = 0.5 * h;
    double a1x = hh * (a[0] + b[0]), a1y = hh * (a[1] + b[1]), a1z = hh * (a[2] + b[2]);
    double k = K2 * h;
    double a2x = k * (b[0] - a[0]), a2y = k * (b[1] - a[1]), a2z = k * (b[2] - a[2]);
    phi[0] = a1x + (a1y * a2z - a1z * a2y) / 12.0;
    phi[1] = a1y + (a1z * a2x - a1x * a2z) / 12.0;
    phi[2] = a1z + (a1x * a2y - a1y * a2x) / 12.0;
}

static void
magnus6(double h, const double *a, const double *b, const double *c, double *phi)
{
    double a1x = h * b[0], a1y = h * b[1], a1z = h * b[2];
    double k = K3A * h;
    double a2x = k * (c[0] - a[0]), a2y = k * (c[1] - a[1]), a2z = k * (c[2] - a[2]);
    k = K3B * h;
    double a3x = k * (c[0] - 2.0 * b[0] + a[0]);
    double a3y = k * (c[1] - 2.0 * b[1] + a[1]);
    double a3z = k * (c[2] - 2.0 * b[2] + a[2]);
    double c1x = a2y * a1z - a2z * a1y;
    double c1y = a2z * a1x - a2x * a1z;
    double c1z = a2x * a1y - a2y * a1x;
    double ux = 2.0 * a3x + c1x, uy = 2.0 * a3y + c1y, uz = 2.0 * a3z + c1z;
    double c2x = -(uy * a1z - uz * a1y) / 60.0;
    double c2y = -(uz * a1x - ux * a1z) / 60.0;
    double c2z = -(ux * a1y - uy * a1x) / 60.0;
    double px = a2x + c2x, py = a2y + c2y, pz = a2z + c2z;
    double qx = -20.0 * a1x - a3x + c1x, qy = -20.0 * a1y - a3y + c1y, qz = -20.0 * a1z - a3z + c1z;
    phi[0] = a1x + a3x / 12.0 + (py * qz - pz * qy) / 240.0;
    phi[1] = a1y + a3y / 12.0 + (pz * qx - px * qz) / 240.0;
    phi[2] = a1z + a3z / 12.0 + (px * qy - py * qx) / 240.0;
}

/* magnus.step over the last interval of the n nodes nd (oldest first), k rate coefficients */
static void
poly_step(double (*nd)[4], int n, int k, int avg, int gauss, double *phi)
{
    double t0 = nd[n - 2][0];
    double h = nd[n - 1][0] - t0;
    int m = avg ? k + 1 : k;
    double y[MAX_NODES], c[3][MAX_NODES];
    for (int j = 0; j < m; j++)
        y[j] = nd[n - 1 - j][0] - t0;
    int first;
    if (avg) {
        for (int i = 0; i < 3; i++) {
            c[i][0] = 0.0;
            for (int j = 0; j < k; j++)
                c[i][j + 1] = nd[n - 1 - j][1 + i];
        }
        first = 2;
    } else {
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < k; j++)
                c[i][j] = nd[n - 1 - j][1 + i];
        first = 1;
    }
    for (int o = first; o < m; o++) {
        for (int j = m - 1; j >= o; j--) {
            double r = 1.0 / (y[j] - y[j - o]);
            for (int i = 0; i < 3; i++)
                c[i][j] = (c[i][j] - c[i][j - 1]) * r;
        }
    }
    double pts[3][3];
    const double *gp = gauss == 2 ? GP2 : GP3;
    for (int g = 0; g < gauss; g++) {
        double x = gp[g] * h;
        double p[3] = {c[0][m - 1], c[1][m - 1], c[2][m - 1]};
        if (avg) {
            double d[3] = {0.0, 0.0, 0.0};
            for (int j = m - 2; j >= 0; j--) {
                double u = x - y[j];
                for (int i = 0; i < 3; i++)
                    d[i] = d[i] * u + p[i];
                if (j)
                    for (int i = 0; i < 3; i++)
                        p[i] = p[i] * u + c[i][j];
            }
            for (int i = 0; i < 3; i++)
                pts[g][i] = d[i];
        } else {
            for (int j = m - 2; j >= 0; j--) {
                double u = x - y[j];
                for (int i = 0; i < 3; i++)
                    p[i] = p[i] * u + c[i][j];
            }
            for (int i = 0; i < 3; i++)
                pts[g][i] = p[i];
        }
    }
    if (gauss == 2)
        magnus4(h, pts[0], pts[1], phi);
    else
        magnus6(h, pts[0], pts[1], pts[2], phi);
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

/* The hot path for a sample given as C values. 1: accepted on the hot path; 0: not a
 * hot-path sample (nothing changed); -1: error. stamp_obj may be NULL (made when needed). */
int
fk_hot_values(Base *self, long long stamp, const double *w, PyObject *stamp_obj)
{
    if (!self->has_stamp || !self->fast || !self->initialized || self->method == M_OTHER)
        return 0;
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
    double t = (double)(stamp - self->epoch_ns) * 1e-9;
    Py_ssize_t len = PyList_GET_SIZE(hist);
    int avg = self->average != 0;
    int k = self->method == M_MAGNUS6 ? 6 : 4;
    int size = avg ? k + 1 : k;
    if (self->method == M_EXP) {
        double prev[4];
        if (node_values(PyList_GET_ITEM(hist, len - 1), prev) < 0)
            return 0;
        PyObject *node = make_node(t, wx, wy, wz);
        if (node == NULL || PyList_SetItem(hist, len - 1, node) < 0)   /* steals node */
            return -1;
        if (avg)
            q_times_exp(self->q, wx * dt, wy * dt, wz * dt);
        else
            q_times_exp(self->q, prev[1] * dt, prev[2] * dt, prev[3] * dt);
    } else if (len >= size) {
        double nd[MAX_NODES][4];
        for (int j = 0; j < size - 1; j++)
            if (node_values(PyList_GET_ITEM(hist, len - size + 1 + j), nd[j]) < 0)
                return 0;
        nd[size - 1][0] = t;
        nd[size - 1][1] = wx;
        nd[size - 1][2] = wy;
        nd[size - 1][3] = wz;
        PyObject *node = make_node(t, wx, wy, wz);
        if (node == NULL)
            return -1;
        int r = PyList_Append(hist, node);
        Py_DECREF(node);
        if (r < 0 || PySequence_DelSlice(hist, 0, PyList_GET_SIZE(hist) - size) < 0)
            return -1;
        double phi[3];
        poly_step(nd, size, usable_window(nd, size, k, avg), avg, self->method == M_MAGNUS6 ? 3 : 2, phi);
        q_times_exp(self->q, phi[0], phi[1], phi[2]);
    } else {
        /* Magnus start-up (fewer nodes than the window): the Python step */
        PyObject *so = stamp_obj ? (Py_INCREF(stamp_obj), stamp_obj) : PyLong_FromLongLong(stamp);
        PyObject *a1 = PyFloat_FromDouble(dt), *a2 = PyFloat_FromDouble(wx);
        PyObject *a3 = PyFloat_FromDouble(wy), *a4 = PyFloat_FromDouble(wz), *r = NULL;
        if (so && a1 && a2 && a3 && a4)
            r = PyObject_CallMethodObjArgs((PyObject *)self, s_step, so, a1, a2, a3, a4, NULL);
        Py_XDECREF(so);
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

/* fk_hot_values for Python arguments (an exact int stamp and a 3-tuple/list of floats) */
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
    return fk_hot_values(self, stamp, w, stamp_obj);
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

/* integrator.q_at_stamp into out */
int
fk_q_at_stamp(Base *self, double *out)
{
    memcpy(out, self->q, sizeof(self->q));
    if (self->offset_ns == 0 || self->hist == NULL || !PyList_CheckExact(self->hist)
        || PyList_GET_SIZE(self->hist) < 1)
        return 0;
    double nd[4];
    if (node_values(PyList_GET_ITEM(self->hist, PyList_GET_SIZE(self->hist) - 1), nd) < 0) {
        PyErr_SetString(PyExc_TypeError, "_hist nodes must be (t, wx, wy, wz) float tuples");
        return -1;
    }
    double d = (double)(-self->offset_ns) * 1e-9;
    q_times_exp(out, nd[1] * d, nd[2] * d, nd[3] * d);
    return 0;
}

/* angular_velocity (the last node's rates) into out */
int
fk_last_rate(Base *self, double *out)
{
    out[0] = out[1] = out[2] = 0.0;
    if (self->hist == NULL || !PyList_CheckExact(self->hist) || PyList_GET_SIZE(self->hist) < 1)
        return 0;
    double nd[4];
    if (node_values(PyList_GET_ITEM(self->hist, PyList_GET_SIZE(self->hist) - 1), nd) < 0) {
        PyErr_SetString(PyExc_TypeError, "_hist nodes must be (t, wx, wy, wz) float tuples");
        return -1;
    }
    memcpy(out, nd + 1, 3 * sizeof(double));
    return 0;
}

/* _run_batch(stamps, rates, accel, valid, q_out, w_out, code_out, codes): update() per row,
 * the hot path in C and every other sample through _update_slow, as the Python twin does. */
static PyObject *
Base_run_batch(Base *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError,
                        "_run_batch(stamps, rates, accel, valid, q_out, w_out, code_out, codes)");
        return NULL;
    }
    Py_buffer vs = {0}, vr = {0}, va = {0}, vv = {0}, vq = {0}, vw = {0}, vc = {0};
    PyObject *codes = args[7], *res = NULL;
    int have_a = args[2] != Py_None, have_v = args[3] != Py_None;
    if (PyObject_GetBuffer(args[0], &vs, PyBUF_C_CONTIGUOUS) < 0)
        return NULL;
    if (PyObject_GetBuffer(args[1], &vr, PyBUF_C_CONTIGUOUS) < 0)
        goto done;
    if (have_a && PyObject_GetBuffer(args[2], &va, PyBUF_C_CONTIGUOUS) < 0)
        goto done;
    if (have_v && PyObject_GetBuffer(args[3], &vv, PyBUF_C_CONTIGUOUS) < 0)
        goto done;
    if (PyObject_GetBuffer(args[4], &vq, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0)
        goto done;
    if (PyObject_GetBuffer(args[5], &vw, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0)
        goto done;
    if (PyObject_GetBuffer(args[6], &vc, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0)
        goto done;
    Py_ssize_t n = vs.len / 8;
    if (vs.len != n * 8 || vr.len != n * 24 || (have_a && va.len != n * 24) || (have_v && vv.len != n)
        || vq.len != n * 32 || vw.len != n * 24 || vc.len != n || !PyDict_Check(codes)) {
        PyErr_SetString(PyExc_ValueError, "_run_batch: need stamps (N,) int64, rates (N, 3), accel "
                        "(N, 3) or None, valid (N,) uint8 or None, q_out (N, 4), w_out (N, 3), "
                        "code_out (N,) int8");
        goto done;
    }
    const long long *st = (const long long *)vs.buf;
    const double *rt = (const double *)vr.buf, *ac = have_a ? (const double *)va.buf : NULL;
    const unsigned char *ok = have_v ? (const unsigned char *)vv.buf : NULL;
    double *qo = (double *)vq.buf, *wo = (double *)vw.buf;
    signed char *co = (signed char *)vc.buf;
    PyObject *acc_code = PyDict_GetItemWithError(codes, s_accepted);
    if (acc_code == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_KeyError, "codes has no 'accepted'");
        goto done;
    }
    long code_accepted = PyLong_AsLong(acc_code);
    if (code_accepted == -1 && PyErr_Occurred())
        goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        int r = (ok == NULL || ok[i]) ? fk_hot_values(self, st[i], rt + 3 * i, NULL) : 0;
        if (r < 0)
            goto done;
        if (r > 0) {
            co[i] = (signed char)code_accepted;
        } else {
            PyObject *so = PyLong_FromLongLong(st[i]);
            PyObject *ro = Py_BuildValue("(ddd)", rt[3 * i], rt[3 * i + 1], rt[3 * i + 2]);
            PyObject *ao = ac ? Py_BuildValue("(ddd)", ac[3 * i], ac[3 * i + 1], ac[3 * i + 2])
                              : (Py_INCREF(Py_None), Py_None);
            PyObject *vo = (ok == NULL || ok[i]) ? Py_True : Py_False;
            PyObject *status = NULL;
            if (so && ro && ao)
                status = PyObject_CallMethodObjArgs((PyObject *)self, s_update_slow, so, ro, ao, vo, NULL);
            Py_XDECREF(so);
            Py_XDECREF(ro);
            Py_XDECREF(ao);
            if (status == NULL)
                goto done;
            PyObject *c = PyDict_GetItemWithError(codes, status);
            Py_DECREF(status);
            if (c == NULL) {
                if (!PyErr_Occurred())
                    PyErr_SetString(PyExc_KeyError, "_update_slow returned an unknown status");
                goto done;
            }
            long cv = PyLong_AsLong(c);
            if (cv == -1 && PyErr_Occurred())
                goto done;
            co[i] = (signed char)cv;
        }
        if (fk_q_at_stamp(self, qo + 4 * i) < 0 || fk_last_rate(self, wo + 3 * i) < 0)
            goto done;
    }
    Py_INCREF(Py_None);
    res = Py_None;
done:
    PyBuffer_Release(&vs);
    if (vr.obj)
        PyBuffer_Release(&vr);
    if (va.obj)
        PyBuffer_Release(&va);
    if (vv.obj)
        PyBuffer_Release(&vv);
    if (vq.obj)
        PyBuffer_Release(&vq);
    if (vw.obj)
        PyBuffer_Release(&vw);
    if (vc.obj)
        PyBuffer_Release(&vc);
    return res;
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
                   : PyUnicode_Compare(v, s_magnus4) == 0 ? M_MAGNUS4
                   : PyUnicode_Compare(v, s_magnus6) == 0 ? M_MAGNUS6 : M_OTHER;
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
    {"_epoch_ns", T_LONGLONG, offsetof(Base, epoch_ns), 0, NULL},
    {"_offset_ns", T_LONGLONG, offsetof(Base, offset_ns), 0, NULL},
    {"_average", T_BOOL, offsetof(Base, average), 0, NULL},
    {"_hist", T_OBJECT, offsetof(Base, hist), 0, NULL},
    {"counts", T_OBJECT, offsetof(Base, counts), 0, NULL},
    {NULL}
};

static PyMethodDef Base_methods[] = {
    {"update", (PyCFunction)(void (*)(void))Base_update, METH_FASTCALL | METH_KEYWORDS,
     "update(stamp_ns, rate, accel=None, rates_valid=True): see AttitudeIntegrator.update"},
    {"_run_batch", (PyCFunction)(void (*)(void))Base_run_batch, METH_FASTCALL,
     "_run_batch(stamps, rates, accel, valid, q_out, w_out, code_out, codes): see AttitudeIntegrator.run"},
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


/* ------------------------------------------------------------ frame tree ---- */

/* n doubles of a sequence into out; -1 with an exception set */
static int
get_doubles(PyObject *seq, double *out, Py_ssize_t n)
{
    PyObject *f = PySequence_Fast(seq, "a sequence of numbers is needed");
    if (f == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(f) != n) {
        Py_DECREF(f);
        PyErr_Format(PyExc_ValueError, "%zd numbers are needed", n);
        return -1;
    }
    PyObject **it = PySequence_Fast_ITEMS(f);
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(it[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(f);
            return -1;
        }
    }
    Py_DECREF(f);
    return 0;
}

static PyObject *
tuple3(double x, double y, double z)
{
    return Py_BuildValue("(ddd)", x, y, z);
}

/* v rotated by the unit quaternion (w, x, y, z): v + w t + (x, y, z) x t with t = 2 (x, y, z) x v,
   in the order of operations of frame_tree._frame_apply */
static inline void
qrot(double w, double x, double y, double z, double vx, double vy, double vz, double *o)
{
    double tx = 2.0 * (y * vz - z * vy), ty = 2.0 * (z * vx - x * vz), tz = 2.0 * (x * vy - y * vx);
    o[0] = vx + w * tx + y * tz - z * ty;
    o[1] = vy + w * ty + z * tx - x * tz;
    o[2] = vz + w * tz + x * ty - y * tx;
}

/* frame_tree._frame_apply, the same operations in the same order (bit for bit) */
static PyObject *
frame_apply(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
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
    double w0 = dq[0], x0 = dq[1], y0 = dq[2], z0 = dq[3];
    double o[3];
    if (inv) {
        double wp[3];
        qrot(w0, x0, y0, z0, dwc[0], dwc[1], dwc[2], wp);       /* w of D in its parent's axes */
        double px = dp[0], py = dp[1], pz = dp[2];
        double ux = dv[0] - (wp[1] * pz - wp[2] * py), uy = dv[1] - (wp[2] * px - wp[0] * pz),
               uz = dv[2] - (wp[0] * py - wp[1] * px);
        x0 = -x0;
        y0 = -y0;
        z0 = -z0;
        qrot(w0, x0, y0, z0, px, py, pz, o);
        dp[0] = -o[0];
        dp[1] = -o[1];
        dp[2] = -o[2];
        qrot(w0, x0, y0, z0, ux, uy, uz, o);
        dv[0] = -o[0];
        dv[1] = -o[1];
        dv[2] = -o[2];
        dwc[0] = -wp[0];
        dwc[1] = -wp[1];
        dwc[2] = -wp[2];
    }
    double l0 = c[0], l1 = c[1], l2 = c[2], l3 = c[3], r0 = c[4], r1 = c[5], r2 = c[6], r3 = c[7];
    double lpx = c[8], lpy = c[9], lpz = c[10], rpx = c[11], rpy = c[12], rpz = c[13];
    double a = c[14], b = c[15], c_ = c[16], d = c[17], e = c[18], f = c[19], g = c[20], h = c[21],
           k = c[22];
    double ra = c[23], rb = c[24], rc = c[25], rd = c[26], re = c[27], rf = c[28], rg = c[29],
           rh = c[30], rk = c[31];
    double q[4] = {0, 0, 0, 0}, yx, yy, yz;
    if (kind == 3) {
        double m0 = l0 * w0 - l1 * x0 - l2 * y0 - l3 * z0;
        double m1 = l0 * x0 + l1 * w0 + l2 * z0 - l3 * y0;
        double m2 = l0 * y0 - l1 * z0 + l2 * w0 + l3 * x0;
        double m3 = l0 * z0 + l1 * y0 - l2 * x0 + l3 * w0;
        q[0] = m0 * r0 - m1 * r1 - m2 * r2 - m3 * r3;
        q[1] = m0 * r1 + m1 * r0 + m2 * r3 - m3 * r2;
        q[2] = m0 * r2 - m1 * r3 + m2 * r0 + m3 * r1;
        q[3] = m0 * r3 + m1 * r2 - m2 * r1 + m3 * r0;
        yx = rpx;
        yy = rpy;
        yz = rpz;
    } else if (kind == 1) {
        yx = ra * vec[0] + rb * vec[1] + rc * vec[2] + rpx;
        yy = rd * vec[0] + re * vec[1] + rf * vec[2] + rpy;
        yz = rg * vec[0] + rh * vec[1] + rk * vec[2] + rpz;
    } else {
        yx = ra * vec[0] + rb * vec[1] + rc * vec[2];
        yy = rd * vec[0] + re * vec[1] + rf * vec[2];
        yz = rg * vec[0] + rh * vec[1] + rk * vec[2];
    }
    qrot(w0, x0, y0, z0, yx, yy, yz, o);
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
    qrot(w0, x0, y0, z0, dwc[0], dwc[1], dwc[2], o);          /* w of D in its parent's axes */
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
    yx = ra * pt[0] + rb * pt[1] + rc * pt[2] + rpx;
    yy = rd * pt[0] + re * pt[1] + rf * pt[2] + rpy;
    yz = rg * pt[0] + rh * pt[1] + rk * pt[2] + rpz;
    qrot(w0, x0, y0, z0, yx, yy, yz, o);
    double sx = o[0], sy = o[1], sz = o[2];
    double ux = dv[0] + wpy * sz - wpz * sy + zx;
    double uy = dv[1] + wpz * sx - wpx * sz + zy;
    double uz = dv[2] + wpx * sy - wpy * sx + zz;
    return tuple3(a * ux + b * uy + c_ * uz, d * ux + e * uy + f * uz, g * ux + h * uy + k * uz);
}

/* ---------------------------------------------------------------- module ---- */

static PyMethodDef module_methods[] = {
    {"quat_to_matrix", (PyCFunction)(void (*)(void))quat_to_matrix, METH_FASTCALL,
     "quat_to_matrix(q, out, tol) -> -1 or the first bad row"},
    {"rotate_vectors", (PyCFunction)(void (*)(void))rotate_vectors, METH_FASTCALL,
     "rotate_vectors(q, v, out, tol) -> -1 or the first bad row"},
    {"frame_apply", (PyCFunction)(void (*)(void))frame_apply, METH_FASTCALL,
     "frame_apply(consts, sample, inv, kind, vec, pt): frame_tree._frame_apply compiled"},
    {"filter_batch", (PyCFunction)(void (*)(void))fk_filter_batch, METH_FASTCALL,
     "filter_batch(it, params, flags, stamps, rates, accel, valid, mag_stamps, mag_fields, q_out, "
     "w_out, sd_out, code_out, codes) -> filter counts: aiding.AttitudeFilter over arrays"},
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
    INTERN(s_magnus6, "magnus6");
    INTERN(s_rates_valid, "rates_valid");
    INTERN(s_accel, "accel");
#undef INTERN
    double s3 = sqrt(3.0), s15 = sqrt(15.0);
    GP2[0] = 0.5 - s3 / 6.0;
    GP2[1] = 0.5 + s3 / 6.0;
    GP3[0] = 0.5 - s15 / 10.0;
    GP3[1] = 0.5;
    GP3[2] = 0.5 + s15 / 10.0;
    K2 = s3;
    K3A = s15 / 3.0;
    K3B = 10.0 / 3.0;
    PyObject *base = PyType_FromSpec(&Base_spec);
    if (base == NULL || fk_filter_init() < 0 || PyModule_AddObject(m, "IntegratorBase", base) < 0) {
        Py_XDECREF(base);
        Py_DECREF(m);
        return NULL;
    }
    fk_base_type = base;    /* borrowed: the module holds the type */
    return m;
}
