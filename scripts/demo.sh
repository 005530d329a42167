#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the main job end to end (see README).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
. scripts/env.sh
exec python -m frames_kin.tools.demo "$@"
