# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Sourced by scripts/test.sh and scripts/demo.sh after scripts/setup.sh: the venv, the colcon
# install space, and DDS on loopback with a domain id of this run.
# shellcheck disable=SC1091
. .venv/bin/activate
set +u
# shellcheck disable=SC1091
. install/setup.bash
set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( (RANDOM % 80) + 10 ))}
