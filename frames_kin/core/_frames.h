/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * The frame lookup (_frames.c), for the module table.
 */
#ifndef FRAMES_KIN_FRAMES_H
#define FRAMES_KIN_FRAMES_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

PyObject *fk_frame_apply(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);

#endif
