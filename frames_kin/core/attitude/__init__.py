# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The attitude estimator: propagation from body rates and the filter that aids it.

- ``integrator``: ``AttitudeIntegrator``, the stream rules and the propagation methods;
- ``magnus``: the polynomial Magnus steps; ``timing``: gyro-to-truth time offset;
- ``aiding``: ``AttitudeFilter``, gravity and magnetometer aiding, with its parts ``gyro_bias``,
  ``rest``, ``mag_heading`` and ``lowpass``;
- ``batch``: ``propagate`` / ``filter_run``, whole arrays through the integrator or the filter.

The compiled twins of these loops are the C kernels of ``frames_kin.core._kernels`` (core/*.c).
"""
