#!/usr/bin/env bash
# Runs every libFuzzer harness of fuzz/ (built by build_fuzz.sh, which this calls first) on its
# committed corpus, one after another, and fails on any crash, leak, sanitizer report, timeout or
# out-of-memory.
#   bash scripts/run_fuzz.sh [RUNS | SECONDSs]    (default 2000: executions per harness;
#                                                  "600s": 600 s per harness)
# HOOD_FUZZ_TARGETS (default: all) picks harnesses, e.g. "mesh scene". The committed fuzz/corpus/
# is only read: new inputs go to a scratch corpus, fresh for a number of runs (so that the short
# run of run_tests.sh takes the same time every time), kept in $HOOD_FUZZ_BUILD/work/ between
# timed runs (a longer campaign resumes where it stopped). Crash inputs are written to
# $HOOD_FUZZ_BUILD/artifacts/. Per harness: the libFuzzer log in $HOOD_FUZZ_BUILD/logs/, and one
# summary line (executions, exec/s).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "${here}/env.sh"
build=${HOOD_FUZZ_BUILD:-${HOOD_WS}/fuzz}
export HOOD_FUZZ_BUILD=${build}
budget=${1:-2000}
targets=${HOOD_FUZZ_TARGETS:-mesh urdf safetensors scene body_input}
if [[ ${budget} =~ ^([0-9]+)s$ ]]; then
  limit=(-max_total_time="${BASH_REMATCH[1]}")
  scratch=${build}/work
elif [[ ${budget} =~ ^[0-9]+$ ]]; then
  limit=(-runs="${budget}")
  mkdir -p "${build}"
  scratch=$(mktemp -d "${build}/scratch.XXXXXX")
  trap 'rm -rf "${scratch}"' EXIT
else
  echo "run_fuzz: the argument must be a number of runs (2000) or of seconds (600s)" >&2
  exit 2
fi

bash "${here}/build_fuzz.sh" >/dev/null
mkdir -p "${build}/logs" "${build}/artifacts"
failed=()
for t in ${targets}; do
  exe=${build}/fuzz_${t}
  corpus=${HOOD_REPO}/fuzz/corpus/${t}
  work=${scratch}/${t}
  log=${build}/logs/fuzz_${t}.log
  mkdir -p "${work}"
  args=("${limit[@]}" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 -max_len=8192
        -print_final_stats=1 -artifact_prefix="${build}/artifacts/${t}-")
  dict=${HOOD_REPO}/fuzz/dict/${t}.dict
  [ -f "${dict}" ] && args+=(-dict="${dict}")
  # ASan's leak check and UBSan's reports are fatal; detect_leaks runs at exit of each input.
  if ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 \
    LSAN_OPTIONS=suppressions=${HOOD_REPO}/fuzz/lsan.supp:print_suppressions=0 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "${exe}" "${args[@]}" "${work}" "${corpus}" >"${log}" 2>&1; then
    status=ok
  else
    status=FAILED
    failed+=("${t}")
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "${log}" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "${log}" | tail -1)
  echo "run_fuzz: fuzz_${t}: ${status}, ${runs:-?} executions, ${speed:-?} exec/s (log: ${log})"
  if [ "${status}" != ok ]; then
    grep -E "ERROR|SUMMARY|Test unit written|deadly|out-of-memory|runtime error" "${log}" | head -20 >&2 || true
  fi
done
if ((${#failed[@]})); then
  echo "run_fuzz: crashes in: ${failed[*]} (inputs in ${build}/artifacts/)" >&2
  exit 1
fi
echo "run_fuzz: all harnesses clean"
