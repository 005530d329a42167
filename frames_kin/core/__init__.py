# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Pure maths core (no rclpy, no rosbags): see docs/conventions.md."""
