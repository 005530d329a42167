/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * IntegratorBase of frames_kin.core._kernels: the per-sample hot path of
 * integrator.AttitudeIntegrator.update for a good sample in order (exp, magnus4, magnus6; both
 * rate models; magnus.py repeated step for step), and _run_batch, the loop of
 * AttitudeIntegrator.run. Everything else goes to the subclass's _update_slow. Built with
 * -ffp-contract=off, so a step is bit-identical to the Python one.
 */
#include "_integrator.h"

#include <structmember.h>
#include <math.h>
#include <string.h>

#include "fk_args.h"
#include "fk_quat.h"

PyObject *fk_base_type = NULL;
static PyObject *s_accepted, *s_update_slow, *s_step, *s_exp, *s_magnus4, *s_magnus6, *s_rates_valid,
    *s_accel;
/* magnus.GAUSS_POINTS and the step constants, computed as the Python module does */
static double GP2[2], GP3[3], K2, K3A, K3B;
/* magnus.SPACING_RATIO */
#define RATIO4 0.25
#define RATIO6 0.7
#define MAX_NODES 8     /* nodes a step reads: at most 7 (magnus6, rate model average) */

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
            fk_q_times_exp(self->q, wx * dt, wy * dt, wz * dt);
        else
            fk_q_times_exp(self->q, prev[1] * dt, prev[2] * dt, prev[3] * dt);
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
        fk_q_times_exp(self->q, phi[0], phi[1], phi[2]);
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
    fk_q_times_exp(out, nd[1] * d, nd[2] * d, nd[3] * d);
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

long
fk_accepted_code(PyObject *codes)
{
    PyObject *c = PyDict_GetItemWithError(codes, s_accepted);
    if (c == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_KeyError, "codes has no 'accepted'");
        return -1;
    }
    return PyLong_AsLong(c);
}

long
fk_update_values(Base *self, long long stamp, const double *w, const double *a, int ok, PyObject *codes,
                 long code_accepted)
{
    int r = ok ? fk_hot_values(self, stamp, w, NULL) : 0;
    if (r < 0)
        return -1;
    if (r > 0)
        return code_accepted;
    PyObject *so = PyLong_FromLongLong(stamp);
    PyObject *ro = Py_BuildValue("(ddd)", w[0], w[1], w[2]);
    PyObject *ao = a ? Py_BuildValue("(ddd)", a[0], a[1], a[2]) : (Py_INCREF(Py_None), Py_None);
    PyObject *status = NULL;
    if (so && ro && ao)
        status = PyObject_CallMethodObjArgs((PyObject *)self, s_update_slow, so, ro, ao,
                                            ok ? Py_True : Py_False, NULL);
    Py_XDECREF(so);
    Py_XDECREF(ro);
    Py_XDECREF(ao);
    if (status == NULL)
        return -1;
    PyObject *c = PyDict_GetItemWithError(codes, status);
    Py_DECREF(status);
    if (c == NULL) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_KeyError, "_update_slow returned an unknown status");
        return -1;
    }
    return PyLong_AsLong(c);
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
    Py_buffer *views[7] = {&vs, &vr, &va, &vv, &vq, &vw, &vc};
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
    long code_accepted = fk_accepted_code(codes);
    if (code_accepted == -1 && PyErr_Occurred())
        goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        long code = fk_update_values(self, st[i], rt + 3 * i, ac ? ac + 3 * i : NULL, ok == NULL || ok[i],
                                     codes, code_accepted);
        if (code == -1 && PyErr_Occurred())
            goto done;
        co[i] = (signed char)code;
        if (fk_q_at_stamp(self, qo + 4 * i) < 0 || fk_last_rate(self, wo + 3 * i) < 0)
            goto done;
    }
    Py_INCREF(Py_None);
    res = Py_None;
done:
    for (int i = 0; i < 7; i++)
        if (views[i]->obj)
            PyBuffer_Release(views[i]);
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

/* n numbers into out, all or none (the q and bias setters); -1 with an exception set */
static int
read_doubles(PyObject *value, double *out, Py_ssize_t n, const char *name, const char *size_fmt)
{
    if (value == NULL) {
        PyErr_Format(PyExc_AttributeError, "cannot delete %s", name);
        return -1;
    }
    double tmp[4];
    if (fk_doubles(value, tmp, n, name, size_fmt) < 0)
        return -1;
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
    return read_doubles(v, self->q, 4, "q", "q must have %zd numbers");
}

static PyObject *
get_bias(Base *self, void *c)
{
    return Py_BuildValue("(ddd)", self->bias[0], self->bias[1], self->bias[2]);
}

static int
set_bias(Base *self, PyObject *v, void *c)
{
    return read_doubles(v, self->bias, 3, "bias", "bias must have %zd numbers");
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
    {Py_tp_doc, "Compiled hot path of AttitudeIntegrator.update (frames_kin.core.attitude.integrator)."},
    {0, NULL}
};

PyType_Spec fk_base_spec = {
    "frames_kin.core._kernels.IntegratorBase", sizeof(Base), 0,
    Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_HAVE_GC, Base_slots
};


int
fk_integrator_init(void)
{
#define INTERN(var, text) if ((var = PyUnicode_InternFromString(text)) == NULL) return -1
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
    return 0;
}
