#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Mutation check (docs/testing.md): every one-line mutant of scripts/mutants.yaml applied in turn
# to a scratch copy of the tree, its tests run there, caught or missed reported; exit 1 below
# 95 % caught. The working tree is never modified. Arguments go to scripts/mutate.py
# (--only ID..., --timeout S, --no-baseline, --keep, -v).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. scripts/env.sh
exec python scripts/mutate.py "$@"
