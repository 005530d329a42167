# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""frames-kin-regress: a suite of replay cases (``suite``), each run by ``case`` in a process of
its own, on this machine or a Dask cluster (``dask_runner``), reported as JUnit, JSON and HTML
(``reports``); ``cli.main`` is the command. Each case calls the replay library
(``frames_kin.tools.replay.replay``) and reads the ``ReplayResult`` it returns."""
from .cli import main

__all__ = ['main']
