#!/usr/bin/env bash
# The whole test suite: installs what it needs (apt), builds, runs every test, fails on any failure.
# Then a short run of every libFuzzer harness (scripts/run_fuzz.sh; HOOD_FUZZ_RUNS executions
# each, default 2000, 0 skips it) fails it on any crash, leak or sanitizer report, and the whole
# suite runs again built with ASan + UBSan (scripts/run_tests_asan.sh, in .ws_asan/; HOOD_ASAN=0
# skips it).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bash "${here}/install_deps.sh"
source "${here}/env.sh"
bash "${here}/check_format.sh"
bash "${here}/build.sh"
bash "${here}/build.sh" tests
bash "${here}/build.sh" benchmarks  # built, not run: a benchmark that no longer compiles fails here
cd "${HOOD_WS}/build"
# ctest judges the results (catkin_make run_tests exits 0 even when tests fail).
ctest --output-on-failure -j"${HOOD_TEST_JOBS:-2}" "$@"
if [ "${HOOD_FUZZ_RUNS:-2000}" != 0 ]; then
  bash "${here}/run_fuzz.sh" "${HOOD_FUZZ_RUNS:-2000}"
fi
if [ "${HOOD_ASAN:-1}" != 0 ]; then
  bash "${here}/run_tests_asan.sh" "$@"
fi
