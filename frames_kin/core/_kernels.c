/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * The module frames_kin.core._kernels: its method table, IntegratorBase, FilterState and
 * FILTER_PARAM_NAMES.
 * Each kernel has its own file, and none calls another but the filter, which steps the
 * integrator (docs/kernels.md):
 * - _rotations.c: quat_to_matrix, rotate_vectors and set_threads (batches across threads),
 *   rotate_tuple (one rotation);
 * - _integrator.c: IntegratorBase, the hot path of AttitudeIntegrator.update and run;
 * - _frames.c: frame_apply, frame_tree._frame_apply;
 * - _filter.c: FilterState, AttitudeFilter's per-sample step, and filter_batch, the loop of
 *   core.attitude.batch.filter_run over the same step (through _integrator.h);
 * - fk_quat.h: the quaternion primitives they share.
 * Each kernel repeats, operation for operation, a Python/numpy path that stays in the package
 * as the fallback and as the oracle in the tests. Only the Python C API is used: arrays come in
 * through the buffer protocol, so building needs no numpy headers.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "_filter.h"
#include "_frames.h"
#include "_integrator.h"
#include "_rotations.h"

static PyMethodDef module_methods[] = {
    {"quat_to_matrix", (PyCFunction)(void (*)(void))fk_quat_to_matrix, METH_FASTCALL,
     "quat_to_matrix(q, out, tol) -> -1 or the first bad row"},
    {"rotate_vectors", (PyCFunction)(void (*)(void))fk_rotate_vectors, METH_FASTCALL,
     "rotate_vectors(q, v, out, tol) -> -1 or the first bad row"},
    {"rotate_tuple", (PyCFunction)(void (*)(void))fk_rotate_tuple, METH_FASTCALL,
     "rotate_tuple(q, v) -> q (x) v (x) q*: quaternion.rotate_tuple compiled (no checks)"},
    {"frame_apply", (PyCFunction)(void (*)(void))fk_frame_apply, METH_FASTCALL,
     "frame_apply(consts, sample, inv, kind, vec, pt): frame_tree._frame_apply compiled"},
    {"filter_batch", (PyCFunction)(void (*)(void))fk_filter_batch, METH_FASTCALL,
     "filter_batch(it, params, flags, stamps, rates, accel, valid, mag_stamps, mag_fields, q_out, "
     "w_out, sd_out, code_out, codes) -> filter counts: aiding.AttitudeFilter over arrays"},
    {"set_threads", (PyCFunction)fk_set_threads, METH_O,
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
    PyObject *base = NULL, *names = NULL;
    if (fk_integrator_init() < 0 || (base = PyType_FromSpec(&fk_base_spec)) == NULL
        || PyModule_AddObject(m, "IntegratorBase", base) < 0)
        goto fail;
    fk_base_type = base;    /* borrowed: the module holds the type */
    base = NULL;
    PyObject *filt = NULL;
    if (fk_filter_init() < 0 || (filt = PyType_FromSpec(&fk_filter_spec)) == NULL
        || PyModule_AddObject(m, "FilterState", filt) < 0) {
        Py_XDECREF(filt);
        goto fail;
    }
    names = fk_filter_param_names();
    if (names == NULL || PyModule_AddObject(m, "FILTER_PARAM_NAMES", names) < 0)
        goto fail;
    return m;
fail:
    Py_XDECREF(base);
    Py_XDECREF(names);
    Py_DECREF(m);
    return NULL;
}
