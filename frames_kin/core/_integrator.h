/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * The integrator's step (_integrator.c): the IntegratorBase type for the module table, and the
 * calls through which the filter kernel (_filter.c) steps the integrator as update() does.
 */
#ifndef FRAMES_KIN_INTEGRATOR_H
#define FRAMES_KIN_INTEGRATOR_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

enum { M_EXP = 0, M_MAGNUS4 = 1, M_MAGNUS6 = 2, M_OTHER = 3 };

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
    int method;              /* M_* */
    char average;            /* rate_model 'average' */
    PyObject *method_name;
    PyObject *hist;          /* list of (t_s, wx, wy, wz) */
    PyObject *counts;        /* dict reason -> int */
} Base;

/* The hot path for a sample given as C values: 1 accepted, 0 not a hot-path sample (nothing
 * changed), -1 error. stamp_obj may be NULL (made when needed). */
int fk_hot_values(Base *self, long long stamp, const double *w, PyObject *stamp_obj);
/* codes['accepted'], or -1 with an exception set (codes: a dict) */
long fk_accepted_code(PyObject *codes);
/* update(stamp, w, a or None, ok) for C values, the hot path or else _update_slow: the status's
 * code in codes (code_accepted on the hot path), or -1 with an exception set */
long fk_update_values(Base *self, long long stamp, const double *w, const double *a, int ok,
                      PyObject *codes, long code_accepted);
/* integrator.q_at_stamp and angular_velocity into out; -1 with an exception set */
int fk_q_at_stamp(Base *self, double *out);
int fk_last_rate(Base *self, double *out);

/* the IntegratorBase type: its spec, the type made from it at module init, and the set-up that
 * must come first (-1 with an exception set) */
extern PyType_Spec fk_base_spec;
extern PyObject *fk_base_type;
int fk_integrator_init(void);

#endif
