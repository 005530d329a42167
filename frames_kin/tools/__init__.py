# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames_kin.tools."""
