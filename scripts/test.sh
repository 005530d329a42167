#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Set up (scripts/setup.sh) and run every test: core, integrator, frame tree, packaging, lint,
# the node over real DDS (loopback only), and the bag tools. Extra arguments go to pytest.
#   --busy   run the suite while another process keeps one core busy (a shared CI machine)
set -euo pipefail
cd "$(dirname "$0")/.."
busy=0
args=()
for a in "$@"; do
  if [ "$a" = "--busy" ]; then busy=1; else args+=("$a"); fi
done
bash scripts/setup.sh
# shellcheck disable=SC1091
. scripts/env.sh
export PYTHONPATH="$(pwd):$(pwd)/test${PYTHONPATH:+:$PYTHONPATH}"
hog=""
if [ "$busy" = 1 ]; then
  python -c 'while True: pass' &
  hog=$!
  trap 'kill "$hog" 2>/dev/null || true' EXIT
  echo "[test] one core kept busy by PID $hog"
fi
set +e
# two worker processes (pytest-xdist): most cases wait on real time, DDS or child processes, so
# two share the machine's cores well; each has a DDS domain of its own (test/conftest.py).
# FRAMES_KIN_TEST_WORKERS=0 runs everything in this one process.
python -m pytest test -p no:cacheprovider -q -m "not soak" --durations=25 \
  -n "${FRAMES_KIN_TEST_WORKERS:-2}" --dist loadgroup ${args[@]+"${args[@]}"}
rc=$?
set -e
if [ -n "$hog" ]; then kill "$hog" 2>/dev/null || true; fi
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: treating as a failure" >&2
  exit 1
fi
exit "$rc"
