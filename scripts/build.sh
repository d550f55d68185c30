#!/usr/bin/env bash
# Builds hood_cloth in a catkin workspace at $HOOD_WS (default: .ws/ in the repository), whose
# src/hood_cloth links back to the repository. Extra arguments go to catkin_make (targets, -D...).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
mkdir -p "${HOOD_WS}/src"
ln -sfn "${HOOD_REPO}" "${HOOD_WS}/src/hood_cloth"
jobs=${HOOD_JOBS:-$(nproc)}
cd "${HOOD_WS}"
catkin_make "$@" -j"${jobs}" --cmake-args -DCMAKE_BUILD_TYPE=${HOOD_BUILD_TYPE:-Release} \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON ${HOOD_CMAKE_ARGS:-}
