#!/usr/bin/env bash
# Sets up (idempotent: installs missing packages, builds) and runs every test.
#   scripts/test.sh              the four stages below (what CI runs)
#   scripts/test.sh --quick      stage 1 only: the developer's loop
#   scripts/test.sh [--quick] CTEST_ARGS...   e.g. -R Pcd (stage 4 then skipped)
# Stages, each in its own build folder:
#   1. build/        the normal build (Release, simulation, ROS): every test
#   2. build-nosim/  without the simulation (MuJoCo unfindable): its own tests; what
#                    compiles as in stage 1 comes from ccache (scripts/setup.sh)
#   3. build-asan/   every test but the `campaign` label under AddressSanitizer +
#                    UBSan, LeakSanitizer at exit; every target a unity build. Campaigns (cli.campaign,
#                    slurm.campaign) are many `vsgrasp grasp` processes whose time
#                    goes to MuJoCo and Mesa, which are not instrumented; the grasp
#                    path runs under ASan in cli.suite, cli.crash and the grasp tests,
#                    the campaign's own code (plan, merge, report) in test_campaign.
#   4. build-fuzz/   the fuzz targets of the readers of recorded files (PCD, TUM,
#                    PNG pair, ROS bag, MCAP, rosbag2 SQLite) briefly on their
#                    corpora (clang; not when ctest arguments pick tests), two at a
#                    time. They link no perception, so the clang build is a third
#                    of the tree's. Every target (these and campaign, yaml, refdb,
#                    run) is replayed on its corpus and regressions in stages 1-3
#                    (fuzz.replay.*, under ASan in 3); `scripts/fuzz.sh` fuzzes all.
#                    VSGRASP_FUZZ_TARGETS="..." picks others.
# The `tree` label (style.*, cli.datasets.*: checks of the source tree and scripts,
# the same in every build) runs in stage 1 only.
# VSGRASP_SKIP_NOSIM=1 / VSGRASP_SKIP_SANITIZE=1 / VSGRASP_SKIP_FUZZ=1 skip stages
# 2 / 3 / 4. At the end (also after a failure) each stage's build and test minutes.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSGRASP_BUILD_DIR:-$here/build}"
quick=0
if [ "${1:-}" = --quick ]; then quick=1; shift; fi

# Stage timing: "name|build_s|test_s" rows, printed by the EXIT trap.
timings=()
run_start=$(date +%s)
current="" phase_start=0 build_s=0
stage() {  # stage NAME: a new stage begins (its build is timed first)
  current="$1" phase_start=$(date +%s) build_s=0
  echo "test.sh: stage $1 ($(date -u +%H:%M:%S) UTC)"
}
built() { build_s=$(( $(date +%s) - phase_start )); phase_start=$(date +%s); }
tested() { timings+=("$current|$build_s|$(( $(date +%s) - phase_start ))"); current=""; }
mmss() { printf '%d:%02d' $(( $1 / 60 )) $(( $1 % 60 )); }
report() {
  local rc=$?
  if [ -n "$current" ]; then  # the stage that failed: what it had spent so far
    local now=$(( $(date +%s) - phase_start ))
    if [ "$build_s" = 0 ]; then timings+=("$current (failed)|$now|0"); else timings+=("$current (failed)|$build_s|$now"); fi
  fi
  echo "test.sh: stage times (min:s), $(date -u +%H:%M:%S) UTC"
  printf '  %-44s %7s %7s %7s\n' stage build test total
  local row name b t
  for row in "${timings[@]}"; do
    IFS='|' read -r name b t <<<"$row"
    printf '  %-44s %7s %7s %7s\n' "$name" "$(mmss "$b")" "$(mmss "$t")" "$(mmss $((b + t)))"
  done
  printf '  %-44s %7s %7s %7s\n' "all, setup included" "" "" "$(mmss $(( $(date +%s) - run_start )))"
  exit "$rc"
}
trap report EXIT

stage "1: the normal build"
"$here/scripts/setup.sh"
built
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
tested
if [ "$quick" = 1 ]; then exit 0; fi
if [ "${VSGRASP_SKIP_NOSIM:-0}" != 1 ]; then
  stage "2: without the simulation"
  VSGRASP_SKIP_APT=1 VSGRASP_WITH_SIM=OFF VSGRASP_BUILD_DIR="${build_dir}-nosim" "$here/scripts/setup.sh"
  built
  ctest --test-dir "${build_dir}-nosim" --output-on-failure -j "$(nproc)" -LE tree "$@"
  tested
fi
if [ "${VSGRASP_SKIP_SANITIZE:-0}" != 1 ]; then
  stage "3: ASan + UBSan + LSan (all but campaigns)"
  # Not through ccache: nothing else compiles with these flags; built once, so the
  # libraries are unity builds too (scripts/cmake/VsgraspUnity.cmake).
  VSGRASP_SKIP_APT=1 VSGRASP_CCACHE=0 VSGRASP_SANITIZE=ON VSGRASP_UNITY_ALL=ON VSGRASP_BUILD_DIR="${build_dir}-asan" "$here/scripts/setup.sh"
  built
  # Runtime options and the justified suppressions: scripts/sanitizers/.
  # A test failed only by LeakSanitizer's tracer crashing at exit runs again without the
  # leak check (scripts/sanitizers/rerun_tracer_crashes.sh); every other failure stands.
  ( . "$here/scripts/sanitizers/env.sh" &&
    { ctest --test-dir "${build_dir}-asan" --output-on-failure -j "$(nproc)" -LE 'campaign|tree' "$@" ||
      "$here/scripts/sanitizers/rerun_tracer_crashes.sh" "${build_dir}-asan"; } )
  tested
fi
if [ "${VSGRASP_SKIP_FUZZ:-0}" != 1 ] && [ $# -eq 0 ]; then
  stage "4: fuzz targets, ${VSGRASP_FUZZ_SECONDS:-5} s each"
  # shellcheck disable=SC2086
  VSGRASP_FUZZ_BUILD_DIR="${build_dir}-fuzz" VSGRASP_FUZZ_SEED="${VSGRASP_FUZZ_SEED:-1}" \
    VSGRASP_FUZZ_JOBS="${VSGRASP_FUZZ_JOBS:-$(nproc)}" VSGRASP_FUZZ_TIMES="${build_dir}-fuzz/build_seconds" \
    "$here/scripts/fuzz.sh" "${VSGRASP_FUZZ_SECONDS:-5}" \
    ${VSGRASP_FUZZ_TARGETS:-pcd tum pngpair bag mcap db3}
  # fuzz.sh builds and runs in one call: it leaves the build's seconds for the table.
  build_s=$(cat "${build_dir}-fuzz/build_seconds" 2>/dev/null || echo 0)
  phase_start=$(( phase_start + build_s ))
  tested
fi
echo "test.sh: stage done ($(date -u +%H:%M:%S) UTC)"
