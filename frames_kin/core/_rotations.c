/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Batch rotations of frames_kin.core._kernels, like the numpy code they replace:
 * - quat_to_matrix(q, out, tol): (N, 4) -> (N, 3, 3), like quaternion.matrix_from_quaternion.
 * - rotate_vectors(q, v, out, tol): q (x) v (x) q*, rows broadcast 1 <-> N, like rotate_vector.
 * Both return -1, or the first row whose quaternion is non-finite or further than tol from
 * unit norm (or whose vector is non-finite): the caller then raises through its Python checks.
 * - rotate_tuple(q, v): one rotation of 4 and 3 floats, no checks (quaternion.rotate_tuple),
 *   for rotate_vector's scalar path once it has checked them.
 * Batches of 32768 rows and more are split across set_threads(n) threads (rows are
 * independent: the numbers do not depend on the split).
 */
#include "_rotations.h"
#include "fk_quat.h"

#include <math.h>
#include <string.h>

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

PyObject *
fk_set_threads(PyObject *mod, PyObject *arg)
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

PyObject *
fk_quat_to_matrix(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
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

PyObject *
fk_rotate_vectors(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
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

/* rotate_tuple(q, v): quaternion.rotate_tuple in C; q and v tuples or lists of floats */
PyObject *
fk_rotate_tuple(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
{
    (void)mod;
    double q[4], v[3], out[3];
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "rotate_tuple(q, v)");
        return NULL;
    }
    PyObject *seqs[2] = {args[0], args[1]};
    double *dst[2] = {q, v};
    const Py_ssize_t len[2] = {4, 3};
    for (int k = 0; k < 2; k++) {
        PyObject *o = seqs[k];
        PyObject **items;
        if (PyTuple_CheckExact(o) && PyTuple_GET_SIZE(o) == len[k])
            items = &PyTuple_GET_ITEM(o, 0);
        else if (PyList_CheckExact(o) && PyList_GET_SIZE(o) == len[k])
            items = &PyList_GET_ITEM(o, 0);
        else {
            PyErr_SetString(PyExc_TypeError, "rotate_tuple: q a tuple or list of 4 floats, v of 3");
            return NULL;
        }
        for (Py_ssize_t i = 0; i < len[k]; i++) {
            PyObject *x = items[i];
            dst[k][i] = PyFloat_CheckExact(x) ? PyFloat_AS_DOUBLE(x) : PyFloat_AsDouble(x);
            if (dst[k][i] == -1.0 && PyErr_Occurred())
                return NULL;
        }
    }
    fk_qrotate(q, v, out);
    return Py_BuildValue("(ddd)", out[0], out[1], out[2]);
}
