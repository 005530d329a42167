# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``python -m frames_kin.tools.regress``: the command."""
import sys

from .cli import main

sys.exit(main())
