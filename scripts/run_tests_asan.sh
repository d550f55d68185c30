#!/usr/bin/env bash
# The gtest suite under AddressSanitizer + UndefinedBehaviorSanitizer (-DHOOD_SANITIZE=ON), in a
# workspace of its own ($HOOD_WS, default /tmp/ws_asan), failing on any test failure or
# sanitizer report. Builds only the gtest binaries (and the libraries they link).
# test_train is left out unless HOOD_ASAN_TRAIN=1: it links Debian's libtorch, which is not
# instrumented; the rostests (real nodes, roscore) are left out: see the normal run_tests.sh.
# Extra arguments go to ctest.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export HOOD_WS=${HOOD_WS:-/tmp/ws_asan}
source "${here}/env.sh"
concerns=()
for dir in "${HOOD_REPO}"/test/*/; do
  concern=$(basename "${dir}")
  [ "${concern}" = rostest ] && continue
  [ "${concern}" = train ] && [ "${HOOD_ASAN_TRAIN:-0}" != 1 ] && continue
  compgen -G "${dir}test_*.cpp" >/dev/null && concerns+=("${concern}")
done
targets=("${concerns[@]/#/test_}")
HOOD_BUILD_TYPE=${HOOD_BUILD_TYPE:-RelWithDebInfo} \
  HOOD_CMAKE_ARGS="-DHOOD_SANITIZE=ON ${HOOD_CMAKE_ARGS:-}" bash "${here}/build.sh" "${targets[@]}"
cd "${HOOD_WS}/build"
# halt_on_error: the first report fails the test; leaks are reported at each binary's exit.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=${HOOD_REPO}/fuzz/lsan.supp:print_suppressions=0}
regex=$(IFS='|'; echo "${concerns[*]}")
ctest --output-on-failure -j"${HOOD_TEST_JOBS:-2}" -R "_gtest_test_(${regex})\$" "$@"
