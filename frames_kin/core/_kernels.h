/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Shared between _kernels.c (the integrator's hot path) and _filter.c (the aided filter's
 * batch loop, which steps the integrator through the same hot path).
 */
#ifndef FRAMES_KIN_KERNELS_H
#define FRAMES_KIN_KERNELS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

enum { M_EXP = 0, M_MAGNUS4 = 1, M_MAGNUS6 = 2, M_OTHER = 3 };
#define MAX_NODES 8

typedef struct {
    PyObject_HEAD
    double q[4];
    double bias[3];
    double last_dt;
    double max_rate;
    double max_dt_ns;
    long long stamp_ns;
    long long epoch_ns;      /* node times are (stamp - epoch) * 1e-9 s */
    long long offset_ns;     /* gyro_time_offset */
    int has_stamp;
    int initialized;
    int fast;
    int method;
    char average;            /* rate_model 'average' */
    PyObject *method_name;
    PyObject *hist;          /* list of (t_s, wx, wy, wz) */
    PyObject *counts;        /* dict reason -> int */
} Base;

/* The integrator's hot path for a sample given as C values: 1 accepted, 0 not a hot-path
 * sample (nothing changed), -1 error (see _kernels.c). */
int fk_hot_values(Base *self, long long stamp, const double *w, PyObject *stamp_obj);
/* integrator.q_at_stamp and angular_velocity into out; -1 with an exception set */
int fk_q_at_stamp(Base *self, double *out);
int fk_last_rate(Base *self, double *out);

/* the IntegratorBase type (set at module init) */
extern PyObject *fk_base_type;

/* _filter.c */
int fk_filter_init(void);
PyObject *fk_filter_batch(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);

#endif
