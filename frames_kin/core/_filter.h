/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * The aided filter (_filter.c) for the module table: its batch loop and its per-sample state.
 */
#ifndef FRAMES_KIN_FILTER_H
#define FRAMES_KIN_FILTER_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

PyObject *fk_filter_batch(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);
/* FILTER_PARAM_NAMES: the names of filter_batch's params, in their order (a new tuple) */
PyObject *fk_filter_param_names(void);
/* the FilterState type (AttitudeFilter's per-sample step): its spec and the set-up that must come
 * first (-1 with an exception set) */
extern PyType_Spec fk_filter_spec;
int fk_filter_init(void);

#endif
