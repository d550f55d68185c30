#!/usr/bin/env bash
# The whole test suite: installs what it needs (apt), builds, runs every test, fails on any failure.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bash "${here}/install_deps.sh"
source "${here}/env.sh"
bash "${here}/check_format.sh"
bash "${here}/build.sh"
bash "${here}/build.sh" tests
cd "${HOOD_WS}/build"
# ctest judges the results (catkin_make run_tests exits 0 even when tests fail).
ctest --output-on-failure -j"${HOOD_TEST_JOBS:-2}" "$@"
