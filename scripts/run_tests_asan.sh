#!/usr/bin/env bash
# The whole test suite again, built with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DHOOD_SANITIZE=ON) in a workspace of its own ($HOOD_ASAN_WS, default .ws_asan/ in the
# repository), failing on any test failure or sanitizer report. Every gtest binary and rostest
# runs (the nodes under test are instrumented too; Debian's nodelet manager gets the ASan
# runtime preloaded so that it can load our instrumented nodelet), except cloth_node_hz: a
# publishing-rate check, which the instrumentation's 2-3x slowdown fails by design (the normal
# run keeps it). The rostests run one at a time: their clients wait seconds for answers, which
# an instrumented node on a loaded 2-core machine can miss. Also left to the normal run: the
# engine's 100-frame parity rollout against libtorch (the code of the one-step parity test, which
# runs here, 100 times over: half an hour instrumented). Debian's libtorch is not instrumented:
# test_train checks our code around it.
# Extra arguments go to ctest. Runs after install_deps.sh (scripts/run_tests.sh calls it last).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export HOOD_WS=${HOOD_ASAN_WS:-$(cd "${here}/.." && pwd)/.ws_asan}
unset ROS_HOME ROS_LOG_DIR  # env.sh puts them in this workspace
source "${here}/env.sh"
export HOOD_BUILD_TYPE=${HOOD_BUILD_TYPE:-RelWithDebInfo}
export HOOD_CMAKE_ARGS="-DHOOD_SANITIZE=ON ${HOOD_CMAKE_ARGS:-}"
# The test binaries and what they run (the nodes, hood_sim, hood_train: CMake dependencies of
# the tests); the other tools are not rebuilt instrumented.
bash "${here}/build.sh" tests
cd "${HOOD_WS}/build"
# halt_on_error: the first report fails the test; leaks are reported at each binary's exit.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=${HOOD_REPO}/fuzz/lsan.supp:print_suppressions=0}
export GTEST_FILTER=${GTEST_FILTER:--EngineParity.RolloutOf100FramesMatchesLibtorchAtEveryFrame}
export HOOD_NODELET_LAUNCH_PREFIX="env LD_PRELOAD=$(g++ -print-file-name=libasan.so)"
ctest --output-on-failure -j"${HOOD_TEST_JOBS:-2}" -R "_gtest_" "$@"
ctest --output-on-failure -j1 -R "_rostest_" -E "cloth_node_hz" "$@"
