/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * The aided filter's batch loop (_filter.c), for the module table.
 */
#ifndef FRAMES_KIN_FILTER_H
#define FRAMES_KIN_FILTER_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

PyObject *fk_filter_batch(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);
/* FILTER_PARAM_NAMES: the names of filter_batch's params, in their order (a new tuple) */
PyObject *fk_filter_param_names(void);

#endif
