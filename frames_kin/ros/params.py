# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's parameters: the core's one schema (``frames_kin.core.config``), re-exported
under the name the package has always had."""
from ..core.config import *  # noqa: F401,F403
from ..core.config import __all__  # noqa: F401
