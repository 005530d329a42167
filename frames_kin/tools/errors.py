# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Tool errors: a message for the user and exit code 2, no traceback."""
from ..core.errors import FramesKinError


class ToolError(FramesKinError):
    """Bad input or output for a command-line tool (exit code 2)."""
