#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Set up (scripts/setup.sh) and run the main job end to end (see README).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
. scripts/env.sh
exec python -m frames_kin.tools.demo "$@"
