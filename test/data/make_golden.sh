#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Regenerate the golden bags of test/test_tools.py (run from the repo root after scripts/setup.sh).
# Inputs come from frames-kin-simulate; the *_ref bags are frames-kin-replay's output at the
# time they were made: a test failing against them means the output changed.
set -euo pipefail
. scripts/env.sh 2>/dev/null || . .venv/bin/activate
sim="python -m frames_kin.tools.simulate"
rep="python -m frames_kin.tools.replay"
$sim coning -o test/data/coning_100hz --duration 3 --overwrite
$rep test/data/coning_100hz --truth-topic /ground_truth/pose --init-from-truth -o test/data/coning_100hz_ref --overwrite --quiet
$sim tumbling -o test/data/tumbling_noisy --duration 3 --rest 1 --rate 100 --gyro-noise 0.002 \
  --gyro-bias 0.01,-0.02,0.005 --quantization 0.0005 --seed 7 --overwrite
$rep test/data/tumbling_noisy --truth-topic /ground_truth/pose --init-from-truth --bias-from-rest 0.9 \
  -o test/data/tumbling_noisy_ref --overwrite --quiet
