#!/usr/bin/env bash
# Sets up (idempotent: installs missing packages, builds) and runs every test.
# Extra arguments go to ctest, e.g. scripts/test.sh -R Pcd
# Stages, each in its own build folder:
#   1. build/        the normal build (Release, simulation, ROS): every test
#   2. build-nosim/  without the simulation (MuJoCo unfindable); VSGRASP_SKIP_NOSIM=1 skips it
#   3. build-asan/   every test under AddressSanitizer + UBSan, LeakSanitizer at exit
#   4. build-fuzz/   each fuzz target briefly on its corpus (clang; not when
#                    ctest arguments pick tests)
# VSGRASP_SKIP_SANITIZE=1 / VSGRASP_SKIP_FUZZ=1 skip stages 3 / 4 (on 2 cores
# stage 3 takes ~35 min and stage 4 ~10: all four ~75 min, against CI's 90 min).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSGRASP_BUILD_DIR:-$here/build}"
stage() { echo "test.sh: stage $1 ($(date -u +%H:%M:%S) UTC)"; }
stage "1: the normal build"
"$here/scripts/setup.sh"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
if [ "${VSGRASP_SKIP_NOSIM:-0}" != 1 ]; then
  stage "2: without the simulation"
  VSGRASP_SKIP_APT=1 VSGRASP_WITH_SIM=OFF VSGRASP_BUILD_DIR="${build_dir}-nosim" "$here/scripts/setup.sh"
  ctest --test-dir "${build_dir}-nosim" --output-on-failure -j "$(nproc)" "$@"
fi
if [ "${VSGRASP_SKIP_SANITIZE:-0}" != 1 ]; then
  stage "3: AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer"
  VSGRASP_SKIP_APT=1 VSGRASP_SANITIZE=ON VSGRASP_BUILD_DIR="${build_dir}-asan" "$here/scripts/setup.sh"
  # Runtime options and the justified suppressions: scripts/sanitizers/.
  ( . "$here/scripts/sanitizers/env.sh" && ctest --test-dir "${build_dir}-asan" --output-on-failure -j "$(nproc)" "$@" )
fi
if [ "${VSGRASP_SKIP_FUZZ:-0}" != 1 ] && [ $# -eq 0 ]; then
  stage "4: fuzz targets, ${VSGRASP_FUZZ_SECONDS:-20} s each"
  # shellcheck disable=SC2086
  VSGRASP_FUZZ_BUILD_DIR="${build_dir}-fuzz" VSGRASP_FUZZ_SEED="${VSGRASP_FUZZ_SEED:-1}" \
    "$here/scripts/fuzz.sh" "${VSGRASP_FUZZ_SECONDS:-20}" \
    ${VSGRASP_FUZZ_TARGETS:-}
fi
stage "done"
