# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The tests' helpers (test/support) as the benchmarks' ``support`` package.

This package's path is test/support, so ``from support.realdata import recording`` loads
test/support/realdata.py wherever a benchmark runs from: ``python benchmarks/bench_x.py`` and
benchmarks/run.py alike put benchmarks/ first on the import path, and find this package there.
Nothing changes sys.path; test/support/__init__.py is not run (it holds only a docstring)."""
import pathlib

__path__ = [str(pathlib.Path(__file__).resolve().parents[2] / 'test' / 'support')]
