#!/usr/bin/env bash
# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
# Set up frames_kin on a machine with only Python 3.11: .venv with pinned ROS 2 Jazzy wheels and
# every other dependency, the CMake path fix for custom interfaces, and a colcon build of both
# packages into build/ and install/ (git-ignored). A second run with nothing changed takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
mkdir -p .stamps log

if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv with $PY"
  "$PY" -m venv .venv
fi
# shellcheck disable=SC1091
. .venv/bin/activate

req_hash=$(cat requirements.txt | sha256sum | cut -d' ' -f1)
if [ "$(cat .stamps/requirements 2>/dev/null)" != "$req_hash" ]; then
  echo "[setup] installing requirements.txt into .venv (first run: about a minute)"
  pip install --disable-pip-version-check -q -r requirements.txt
  # The ROS wheels' CMake exports name the build host's Python and numpy include dirs.
  py_inc=$(python -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  np_inc=$(python -c 'import numpy; print(numpy.get_include())')
  for f in "$VIRTUAL_ENV"/share/*/cmake/*_rosidl_generator_pyExport.cmake; do
    sed -i -e "s#/opt/python/cp311-cp311/include/python3.11#${py_inc}#g" \
           -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#${np_inc}#g" "$f"
  done
  echo "$req_hash" > .stamps/requirements
fi

# Rebuild only when what colcon installs has changed (Python sources are symlinked).
src_hash=$( { cat scripts/setup.sh requirements.txt package.xml setup.py setup.cfg frames_kin/core/*.[ch] frames_kin/ros/_srvconv.c; ls config launch frames_kin frames_kin/*/ 2>/dev/null | grep -v '[.]so$';
              cat frames_kin_interfaces/CMakeLists.txt frames_kin_interfaces/package.xml frames_kin_interfaces/srv/*;
              cat third_party/tf2_msgs/CMakeLists.txt third_party/tf2_msgs/package.xml third_party/tf2_msgs/msg/*; } \
            | sha256sum | cut -d' ' -f1)
if [ "$(cat .stamps/colcon 2>/dev/null)" != "$src_hash" ] || [ ! -f install/setup.bash ]; then
  echo "[setup] colcon build (frames_kin_interfaces, frames_kin, tf2_msgs where missing)"
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV"
  export CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
  # tf2_msgs: the pip wheels have none; build ours (third_party/tf2_msgs, the upstream
  # definition) unless the environment already has the real one
  tf2=""
  python -c 'import tf2_msgs.msg' >/dev/null 2>&1 || tf2="third_party/tf2_msgs"
  # shellcheck disable=SC2086
  if ! colcon build --symlink-install --base-paths . frames_kin_interfaces $tf2 \
        --cmake-args -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" \
        > log/colcon-build.txt 2>&1 < /dev/null; then
    cat log/colcon-build.txt >&2
    echo "[setup] colcon build failed (log above)" >&2
    exit 1
  fi
  echo "$src_hash" > .stamps/colcon
fi
echo "[setup] ready: . scripts/env.sh   (venv, install space, tools on PATH, DDS on loopback)"
