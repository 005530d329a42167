/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Batch rotations (_rotations.c), for the module table.
 */
#ifndef FRAMES_KIN_ROTATIONS_H
#define FRAMES_KIN_ROTATIONS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

PyObject *fk_quat_to_matrix(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);
PyObject *fk_rotate_vectors(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);
PyObject *fk_rotate_tuple(PyObject *mod, PyObject *const *args, Py_ssize_t nargs);
PyObject *fk_set_threads(PyObject *mod, PyObject *arg);

#endif
