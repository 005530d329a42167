# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# The shell set-up after scripts/setup.sh:  . scripts/env.sh
# The venv, the colcon install space, the package's commands on PATH (attitude_node and the
# frames-kin-* tools: `ros2 run frames_kin <exe>` on an apt-installed Jazzy), and DDS on
# loopback with a domain id of this shell.
_fk_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck disable=SC1091
. "$_fk_root/.venv/bin/activate"
_fk_u=$(set +o | grep nounset); set +u
# shellcheck disable=SC1091
. "$_fk_root/install/setup.bash"
eval "$_fk_u"
case ":$PATH:" in
  *":$_fk_root/install/frames_kin/lib/frames_kin:"*) ;;
  *) export PATH="$_fk_root/install/frames_kin/lib/frames_kin:$PATH" ;;
esac
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( (RANDOM % 80) + 10 ))}
unset _fk_root _fk_u
