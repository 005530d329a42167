/* Copyright 2026 frames_kin developers
 * SPDX-License-Identifier: Apache-2.0
 *
 * Optional fast conversions for the transform_vector service (module frames_kin.ros._srvconv).
 *
 * rclpy takes a request into a Python message through the C function its type keeps in
 * ``_CONVERT_TO_PY``, and sends a response through ``_CONVERT_FROM_PY``; for
 * frames_kin_interfaces/TransformVector those build and read nested Python messages (two
 * Vector3-like members and a Time, each through its Python constructor and checked setters),
 * most of the server's share of a round trip (docs/node.md). These two functions do the same
 * work on plain tuples:
 *
 * - request_to_tuple(msg): the C request -> (source_frame, target_frame, kind, vx, vy, vz,
 *   px, py, pz, sec, nanosec);
 * - response_from_tuple(obj, msg): a 5-tuple (x, y, z, sec, nanosec) -> a successful C
 *   response (success true, error_code NO_ERROR; message left as created: empty).
 *
 * They are handed to rclpy as capsules (``capsules()``). The struct layouts below are the
 * rosidl C mapping of TransformVector.srv, written out so that building needs only Python.h.
 * LAYOUT_HASHES are the type hashes (RIHS01, which cover every field's name and type) of the
 * request and response they were written from: frames_kin.ros.srvconv uses the capsules only
 * where the installed interface has these hashes (a changed .srv falls back to the message
 * classes before any of its messages is read here), and then checks a round trip both ways.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdbool.h>
#include <stdint.h>

typedef struct {            /* rosidl_runtime_c__String */
    char *data;
    size_t size;
    size_t capacity;
} fk_string;

typedef struct {            /* geometry_msgs__msg__Vector3 and __Point */
    double x, y, z;
} fk_xyz;

typedef struct {            /* builtin_interfaces__msg__Time */
    int32_t sec;
    uint32_t nanosec;
} fk_time;

typedef struct {            /* frames_kin_interfaces__srv__TransformVector_Request */
    fk_string source_frame;
    fk_string target_frame;
    uint8_t kind;
    fk_xyz vector;
    fk_xyz point;
    fk_time stamp;
} fk_tv_request;

typedef struct {            /* frames_kin_interfaces__srv__TransformVector_Response */
    bool success;
    fk_string message;
    fk_xyz vector;
    fk_time stamp;
    uint8_t error_code;
} fk_tv_response;

static PyObject *
request_to_tuple(void *raw)
{
    const fk_tv_request *m = (const fk_tv_request *)raw;
    /* "replace": a frame name that is not UTF-8 still reaches the lookup, which rejects it */
    PyObject *src = PyUnicode_DecodeUTF8(m->source_frame.data, (Py_ssize_t)m->source_frame.size, "replace");
    PyObject *tgt = src ? PyUnicode_DecodeUTF8(m->target_frame.data, (Py_ssize_t)m->target_frame.size,
                                               "replace") : NULL;
    if (!tgt) {
        Py_XDECREF(src);
        return NULL;
    }
    return Py_BuildValue("(NNBdddddd(lk))", src, tgt, m->kind, m->vector.x, m->vector.y, m->vector.z,
                         m->point.x, m->point.y, m->point.z, (long)m->stamp.sec,
                         (unsigned long)m->stamp.nanosec);
}

static bool
response_from_tuple(PyObject *obj, void *raw)
{
    fk_tv_response *m = (fk_tv_response *)raw;
    if (!PyTuple_Check(obj) || PyTuple_GET_SIZE(obj) != 5) {
        PyErr_SetString(PyExc_TypeError, "a fast transform_vector response is (x, y, z, sec, nanosec)");
        return false;
    }
    double v[3];
    for (int i = 0; i < 3; i++) {
        v[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(obj, i));
        if (v[i] == -1.0 && PyErr_Occurred())
            return false;
    }
    long sec = PyLong_AsLong(PyTuple_GET_ITEM(obj, 3));
    if (sec == -1 && PyErr_Occurred())
        return false;
    unsigned long nsec = PyLong_AsUnsignedLong(PyTuple_GET_ITEM(obj, 4));
    if (nsec == (unsigned long)-1 && PyErr_Occurred())
        return false;
    if (sec < INT32_MIN || sec > INT32_MAX || nsec > UINT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "stamp out of builtin_interfaces/Time's range");
        return false;
    }
    m->success = true;
    m->error_code = 0;        /* NO_ERROR */
    m->vector.x = v[0];
    m->vector.y = v[1];
    m->vector.z = v[2];
    m->stamp.sec = (int32_t)sec;
    m->stamp.nanosec = (uint32_t)nsec;
    return true;
}

static PyObject *
capsules(PyObject *self, PyObject *args)
{
    (void)self;
    (void)args;
    PyObject *to_py = PyCapsule_New((void *)request_to_tuple, "frames_kin_request_to_tuple", NULL);
    PyObject *from_py = to_py ? PyCapsule_New((void *)response_from_tuple, "frames_kin_response_from_tuple",
                                              NULL) : NULL;
    if (!from_py) {
        Py_XDECREF(to_py);
        return NULL;
    }
    return Py_BuildValue("(NN)", to_py, from_py);
}

#define REQUEST_HASH "RIHS01_fd138a4435df41caf8c8b6b8539e90b3c41862d5bc245b590ef7c56882e1103e"
#define RESPONSE_HASH "RIHS01_684f71d4e134df9ed4c1acd90ade4c8eeb43cff90a1fc7eb2bbf4d7280e071ff"

static PyMethodDef methods[] = {
    {"capsules", capsules, METH_NOARGS,
     "(request -> tuple, tuple -> response) converters for TransformVector, as capsules for rclpy."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_srvconv", "Fast TransformVector conversions for rclpy (optional).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__srvconv(void)
{
    PyObject *m = PyModule_Create(&module_def);
    if (!m)
        return NULL;
    PyObject *hashes = Py_BuildValue("(ss)", REQUEST_HASH, RESPONSE_HASH);
    int rc = hashes ? PyModule_AddObjectRef(m, "LAYOUT_HASHES", hashes) : -1;
    Py_XDECREF(hashes);
    if (rc < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
