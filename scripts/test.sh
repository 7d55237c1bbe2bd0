#!/usr/bin/env bash
# Sets up (idempotent: installs missing packages, builds) and runs every test.
# Extra arguments go to ctest, e.g. scripts/test.sh -R Pcd
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSGRASP_BUILD_DIR:-$here/build}"
"$here/scripts/setup.sh"
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" "$@"
