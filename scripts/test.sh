#!/usr/bin/env bash
# Sets up (idempotent: installs missing packages, builds) and runs every test.
# Extra arguments go to ctest, e.g. scripts/test.sh -R Pcd
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSGRASP_BUILD_DIR:-$here/build}"
"$here/scripts/setup.sh"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
# Second stage: the same sources without the simulation (VSGRASP_WITH_SIM=OFF,
# MuJoCo unfindable); its own build folder. VSGRASP_SKIP_NOSIM=1 skips it.
if [ "${VSGRASP_SKIP_NOSIM:-0}" != 1 ]; then
  VSGRASP_SKIP_APT=1 VSGRASP_WITH_SIM=OFF VSGRASP_BUILD_DIR="${build_dir}-nosim" "$here/scripts/setup.sh"
  ctest --test-dir "${build_dir}-nosim" --output-on-failure -j "$(nproc)" "$@"
fi
