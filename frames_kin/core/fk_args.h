/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Reading Python arguments, shared by the kernels (header-only, so no kernel file calls another).
 */
#ifndef FRAMES_KIN_FK_ARGS_H
#define FRAMES_KIN_FK_ARGS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* The n numbers of a sequence into out; -1 with an exception set: TypeError not_seq where seq
 * is no sequence, ValueError size_fmt (one %zd, given n) where it has another length. */
static inline int
fk_doubles(PyObject *seq, double *out, Py_ssize_t n, const char *not_seq, const char *size_fmt)
{
    PyObject *f = PySequence_Fast(seq, not_seq);
    if (f == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(f) != n) {
        Py_DECREF(f);
        PyErr_Format(PyExc_ValueError, size_fmt, n);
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

#endif
