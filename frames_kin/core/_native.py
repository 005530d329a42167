# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The optional compiled kernels (``_kernels.c``), or None where they were not built.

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
