# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""``output_decimation: N``: every accepted sample is integrated, every N-th goes out (the
N-th, 2N-th, ... counted from the start; a set attitude goes out at once, uncounted)."""
import numpy as np

__all__ = ['kept', 'published']


def published(n_accepted, every):
    """Whether the ``n_accepted``-th accepted sample (1-based) goes out."""
    return n_accepted % every == 0


def kept(n, every):
    """Indices (into n accepted samples) of those that go out."""
    return np.arange(every - 1, n, every)
