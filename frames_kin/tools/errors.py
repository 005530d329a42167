# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Tool errors: a message for the user and exit code 2, no traceback; a closed stdout (``| head``)
ends a tool quietly."""
import os
import sys

from ..core.errors import FramesKinError

#: The exit code of a tool whose reader went away: a Unix tool killed by SIGPIPE (128 + 13).
BROKEN_PIPE = 141


def broken_pipe():
    """After a BrokenPipeError on stdout: stdout onto /dev/null, so that the interpreter's own
    flush at exit does not raise again, and the exit code to return (no traceback, no message:
    the reader asked for no more)."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)
    except (OSError, ValueError):
        pass
    return BROKEN_PIPE


class ToolError(FramesKinError):
    """Bad input or output for a command-line tool (exit code 2)."""
