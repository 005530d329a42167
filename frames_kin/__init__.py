# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames_kin: attitude integration and frame transforms for ROS 2 (pure-Python core)."""

__version__ = '0.1.0'
