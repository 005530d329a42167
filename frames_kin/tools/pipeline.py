# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's processing for the bag tools: ``core.processing.run`` (the node's own rules in
their array form) with its warnings on stderr and its errors as ``ToolError``."""
import sys

from .errors import ToolError
from ..core.errors import FramesKinError
from ..core.processing import Result, run as _run

__all__ = ['Result', 'run']


def run(imu, params, frames_file, initial_q=None, mag=None, tf_static=(), prog='frames-kin-replay', offline=False):
    """``core.processing.run`` for a tool (see there); warnings go to stderr."""
    try:
        res = _run(imu, params, frames_file, initial_q=initial_q, mag=mag, tf_static=tf_static, offline=offline)
    except FramesKinError as exc:
        raise ToolError(str(exc)) from None
    for w in res.warnings:
        print(f'{prog}: warning: {w}', file=sys.stderr)
    return res
