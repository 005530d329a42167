# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The analytic motions live in the core (``frames_kin.core.motions``); re-exported for tests."""
from frames_kin.core.motions import coning, constant_rate, fixed_axis, SCENARIOS, tumbling  # noqa: F401

MOTIONS = SCENARIOS
