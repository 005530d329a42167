# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``python -m frames_kin.tools.replay``: the command."""
import sys

from . import main

sys.exit(main())
