#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ (clang, -fsanitize=fuzzer,address,undefined) into
# $HOOD_FUZZ_BUILD (default /tmp/hood_fuzz): fuzz_mesh, fuzz_urdf, fuzz_safetensors, fuzz_scene,
# fuzz_body_input. Each compiles only the project sources it needs (fuzz/CMakeLists.txt).
# HOOD_JOBS limits the parallel compile jobs (default: all cores). Extra arguments go to cmake
# --build (e.g. --target fuzz_mesh).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
build=${HOOD_FUZZ_BUILD:-/tmp/hood_fuzz}
jobs=${HOOD_JOBS:-$(nproc)}
if [ ! -f "${build}/CMakeCache.txt" ]; then
  cmake -S "${HOOD_REPO}/fuzz" -B "${build}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ >/dev/null
fi
cmake --build "${build}" -j"${jobs}" "$@"
