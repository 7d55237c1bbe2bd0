#!/usr/bin/env bash
# Fuzzes every reader of outside data (tests/fuzz/fuzz_*.cpp, issue 18) with
# libFuzzer under AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   scripts/fuzz.sh [SECONDS] [--runs N] [TARGET...]
#     VSGRASP_FUZZ_JOBS=N: N targets at a time (default 1)
#     SECONDS per target at most (default 60); --runs N: stop a target after N
#     executions (issue 18's target: 1000000, or 30 min: `fuzz.sh 1800 --runs 1000000`);
#     all targets when none named
#
# Configures and builds build-fuzz/ (VSGRASP_FUZZ_BUILD_DIR) with Debian's clang
# (scripts/setup.sh installs clang-14 and libclang-rt-14-dev), only the fuzz
# targets and the libraries they need. Each target runs from its seed corpus
# (tests/fuzz/corpus/NAME, copied into build-fuzz/corpus/NAME so that what the
# fuzzer adds stays out of the tree) with -timeout=1 (a hang is an input over
# 1 s) and -rss_limit_mb=2048. Findings land in build-fuzz/findings/NAME/
# (crash-*, timeout-*, oom-*, leak-*); the script prints executions per target
# and exits 1 when any target found something. VSGRASP_FUZZ_SEED=N fixes
# libFuzzer's random seed (CI: the same mutations on every machine, only how
# many of them fit in SECONDS differs). Keep a fixed finding's input in
# tests/fuzz/regressions/NAME/: ctest fuzz.replay.NAME replays it in every build.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${VSGRASP_FUZZ_BUILD_DIR:-$here/build-fuzz}"
secs="${1:-60}"
shift || true
case "$secs" in '' | *[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$secs'" >&2; exit 2 ;; esac

runs=""
if [ "${1:-}" = --runs ]; then
  runs="${2:-}"
  case "$runs" in '' | *[!0-9]*) echo "fuzz.sh: --runs needs a whole number, got '$runs'" >&2; exit 2 ;; esac
  shift 2
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for f in "$here"/tests/fuzz/fuzz_*.cpp; do
    n="$(basename "$f" .cpp)"
    targets+=("${n#fuzz_}")
  done
fi

cxx=""
for c in clang++-16 clang++-15 clang++-14 clang++; do
  if command -v "$c" >/dev/null; then cxx="$c"; break; fi
done
if [ -z "$cxx" ]; then echo "fuzz.sh: no clang++ (scripts/setup.sh installs clang-14)" >&2; exit 2; fi
cc="${cxx/clang++/clang}"

start=$(date +%s)
# Line tables only (-gline-tables-only): reports keep file:line, with less to compile and link
# than full debug info (stage 4 of CI was near the budget).
san="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [ ! -f "$build/CMakeCache.txt" ]; then
  # No simulation: no fuzz target needs MuJoCo. ROS bags on when Debian's rosbag_storage
  # is found (fuzz_bag), as in the normal build.
  # Modules (dlopen'ed .so) leave the sanitizer runtime to the executable: no -z defs.
  nice -n 10 cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_MODULE_LINKER_FLAGS="-Wl,-z,undefs" \
    -DVSGRASP_FUZZ=ON -DVSGRASP_WITH_SIM=OFF -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=TRUE -DVSGRASP_WITH_ROS=OFF >/dev/null
fi
nice -n 10 cmake --build "$build" -j "$(nproc)" --target "${targets[@]/#/fuzz_}"
echo "fuzz.sh: build took $(( $(date +%s) - start )) s"
# For scripts/test.sh's stage table.
if [ -n "${VSGRASP_FUZZ_TIMES:-}" ]; then echo $(( $(date +%s) - start )) >"$VSGRASP_FUZZ_TIMES"; fi

tmp="${TMPDIR:-/tmp}"
[ -d /dev/shm ] && [ -w /dev/shm ] && tmp=/dev/shm
# One target: its summary line into $build/findings/NAME/summary, exit 1 on a finding.
run_target() {
  local t="$1"
  local seeds="$here/tests/fuzz/corpus/$t" work="$build/corpus/$t" findings="$build/findings/$t"
  mkdir -p "$work" "$findings"
  local log="$findings/fuzz.log"
  rm -f "$findings"/crash-* "$findings"/timeout-* "$findings"/oom-* "$findings"/leak-* "$findings"/slow-unit-*
  echo "fuzz.sh: $t for $secs s${runs:+ or $runs executions} (log: $log)"
  local rc=0 t0
  t0=$(date +%s)
  # Not nice'd: on a busy machine a niced fuzzer is starved past -timeout=1 and
  # reports hangs that are not there (seen: a 7 ms TUM input "timed out").
  ( cd "$findings" && TMPDIR="$tmp" "$build/bin/fuzz_$t" -max_total_time="$secs" ${runs:+-runs=$runs} ${VSGRASP_FUZZ_SEED:+-seed=$VSGRASP_FUZZ_SEED} -timeout=1 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$findings/" "$work" "$seeds" ) >"$log" 2>&1 || rc=$?
  local execs status="ok"
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  ls "$findings"/crash-* "$findings"/timeout-* "$findings"/oom-* "$findings"/leak-* >/dev/null 2>&1 && rc=${rc/#0/1}
  if [ "$rc" != 0 ]; then
    status="FINDING (exit $rc): $(ls "$findings" | grep -E '^(crash|timeout|oom|leak)-' | tr '\n' ' ')"
    grep -E "^==[0-9]+==ERROR|SUMMARY|fuzz: |ALARM|out-of-memory" "$log" | head -5 >&2 || true
  fi
  printf '%-10s %10s executions in %s s  %s\n' "$t" "${execs:-?}" "$(( $(date +%s) - t0 ))" "$status" >"$findings/summary"
  [ "$rc" = 0 ]
}

# VSGRASP_FUZZ_JOBS targets at a time (default 1; CI: one per core, each fuzzer is one process).
jobs="${VSGRASP_FUZZ_JOBS:-1}"
case "$jobs" in '' | *[!0-9]* | 0) echo "fuzz.sh: VSGRASP_FUZZ_JOBS must be a whole number >= 1, got '$jobs'" >&2; exit 2 ;; esac
found=0
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then wait -n || found=1; running=$((running - 1)); fi
  run_target "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do wait -n || found=1; running=$((running - 1)); done
summary=()
for t in "${targets[@]}"; do summary+=("$(cat "$build/findings/$t/summary" 2>/dev/null || echo "$t: no summary")"); done
echo "fuzz.sh: executions per target"
printf '  %s\n' "${summary[@]}"
exit "$found"
