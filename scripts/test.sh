#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Set up (scripts/setup.sh) and run every test: core, integrator, frame tree, packaging, lint,
# the node over real DDS (loopback only), and the bag tools. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
. scripts/env.sh
export PYTHONPATH="$(pwd):$(pwd)/test${PYTHONPATH:+:$PYTHONPATH}"
set +e
python -m pytest test -p no:cacheprovider -q -m "not soak" "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: treating as a failure" >&2
  exit 1
fi
exit "$rc"
