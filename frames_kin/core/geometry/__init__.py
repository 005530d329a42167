# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""Rotation and frame maths, no state: one module per representation or relation.

- ``quaternion``, ``euler``, ``dcm``, ``angle_axis``: the rotation representations and their
  conversions (scalar-first Hamilton quaternions, all 24 Euler and fixed-angle sequences);
- ``transform``: homogeneous transforms; ``vectors``: vectors in one frame's coordinates;
- ``kinematics``: angular-velocity algebra of moving frames; ``earth``: WGS-84, ECEF and NED;
- ``rosframes``: NED/FRD <-> ENU/FLU (REP-103, REP-145);
- ``checks``: the validators at the core's boundary.
"""
