#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Set up, install the benchmark peers (requirements-bench.txt, not runtime dependencies) and
# run every benchmark; rewrites docs/benchmarks.md. Pass section names to run only those.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
. scripts/env.sh
# this checkout's frames_kin first, as scripts/test.sh has it; the benchmarks find the test
# helpers (test/support) through benchmarks/support, whatever the path
export PYTHONPATH="$(pwd)${PYTHONPATH:+:$PYTHONPATH}"
pip install --disable-pip-version-check -q -r requirements-bench.txt
exec python benchmarks/run.py "$@"
