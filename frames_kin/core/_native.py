# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The optional compiled kernels (``_kernels.c`` and the files beside it: docs/kernels.md), or None
where they were not built.

Every kernel has a pure-Python/numpy twin that gives the same numbers (the tests hold them
to it); ``FRAMES_KIN_PURE_PYTHON=1`` in the environment makes the package use the twins.
Batches of 32768 rows and more are split across ``FRAMES_KIN_THREADS`` threads (default: the
CPUs this process may run on, at most 4; 1 turns it off).
"""
import os

#: ``FRAMES_KIN_PURE_PYTHON=1``: every compiled path of the package is left unused (the ROS
#: layer's service conversions too, frames_kin.ros.srvconv).
PURE_PYTHON = os.environ.get('FRAMES_KIN_PURE_PYTHON', '') not in ('', '0')

kernels = None
if not PURE_PYTHON:
    try:
        from . import _kernels as kernels
    except ImportError:      # built without a C compiler: the Python paths serve
        kernels = None


def c_order(attr, names):
    """The compiled module's ordered names ``attr`` (a parameter block's), held to ``names``, the
    ones the Python side gives values to: the same names, each once, or ImportError (the module
    was built from other sources). Without the kernels: ``names`` as they are."""
    names = tuple(names)
    if kernels is None:
        return names
    c_names = getattr(kernels, attr, None)
    if not isinstance(c_names, tuple):
        why = f'it has no tuple {attr}'
    else:
        only_c, only_py = sorted(set(c_names) - set(names)), sorted(set(names) - set(c_names))
        twice = sorted({n for n in c_names + names if c_names.count(n) > 1 or names.count(n) > 1})
        if not (only_c or only_py or twice):
            return c_names
        why = f'{attr} only in C {only_c}, only in Python {only_py}, twice {twice}'
    raise ImportError(f'{kernels.__file__} does not match this frames_kin ({why}): rebuild the '
                      'kernels (scripts/setup.sh, or python setup.py build_ext --inplace) or set '
                      'FRAMES_KIN_PURE_PYTHON=1')


def _default_threads():
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:       # not on Linux
        cpus = os.cpu_count() or 1
    return min(cpus, 4)


#: Threads a large batch is split across, as configured at import (1 without the kernels).
threads = 1
if kernels is not None:
    try:
        threads = kernels.set_threads(int(os.environ.get('FRAMES_KIN_THREADS', '') or _default_threads()))
    except ValueError:
        raise ValueError('FRAMES_KIN_THREADS must be a whole number, got '
                         f'{os.environ["FRAMES_KIN_THREADS"]!r}') from None
