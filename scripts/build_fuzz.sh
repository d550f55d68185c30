#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ (clang, -fsanitize=fuzzer,address,undefined) into
# $HOOD_FUZZ_BUILD (default: $HOOD_WS/fuzz, i.e. .ws/fuzz/ in the repository): fuzz_mesh,
# fuzz_urdf, fuzz_safetensors, fuzz_scene, fuzz_body_input. Each compiles only the project
# sources it needs (fuzz/CMakeLists.txt): no catkin, no libtorch, no roscpp runtime.
# HOOD_JOBS limits the parallel compile jobs (default: all cores). Extra arguments go to cmake
# --build (e.g. --target fuzz_mesh).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
build=${HOOD_FUZZ_BUILD:-${HOOD_WS}/fuzz}
jobs=${HOOD_JOBS:-$(nproc)}
if [ -f "${build}/CMakeCache.txt" ]; then
  home=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "${build}/CMakeCache.txt")
  if [ "${home}" != "${HOOD_REPO}/fuzz" ]; then
    echo "build_fuzz: ${build} builds ${home}, not ${HOOD_REPO}/fuzz: pick another" \
      "HOOD_FUZZ_BUILD or remove it" >&2
    exit 1
  fi
else
  cmake -S "${HOOD_REPO}/fuzz" -B "${build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ >/dev/null
fi
cmake --build "${build}" -j"${jobs}" "$@"
