#!/usr/bin/env bash
# The trial path under ThreadSanitizer: builds `vsgrasp` in build-tsan/ with
# -fsanitize=thread (gcc, -O1 -g; no ROS, no tests) and runs a small campaign
# with it, so that every trial process is the instrumented binary.
#   scripts/tsan_trials.sh [TRIALS_OPTIONS...]   default: --trials 3 --method vgg
# TSan reports go to build-tsan/reports/tsan.PID (TSAN_OPTIONS log_path); the
# script lists them and exits 1 when there is any. Only our code and the C++
# runtime are instrumented: MuJoCo, Mesa (llvmpipe's threads), OpenCV, PCL and
# glibc are not, so a race inside them, or between them and us on memory that
# only they touch, is not seen; what TSan sees are our accesses and the
# synchronisation through pthread and the allocator.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${VSGRASP_TSAN_BUILD_DIR:-$here/build-tsan}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS="-fsanitize=thread" -DCMAKE_CXX_FLAGS="-fsanitize=thread" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" -DCMAKE_MODULE_LINKER_FLAGS="-Wl,-z,undefs" \
    -DVSGRASP_BUILD_TESTS=OFF -DVSGRASP_WITH_ROS=OFF >/dev/null
fi
cmake --build "$build" -j "$(nproc)" --target vsgrasp vsgrasp_image_codecs vsgrasp_pcl_peer
reports="$build/reports"
rm -rf "$reports"; mkdir -p "$reports"
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(--trials 3 --method vgg)
# TSan needs low-entropy address-space randomisation on recent kernels: run without it.
runner=()
command -v setarch >/dev/null && runner=(setarch "$(uname -m)" -R)
rc=0
TSAN_OPTIONS="log_path=$reports/tsan:halt_on_error=0:second_deadlock_stack=1:history_size=4" \
  "${runner[@]}" "$build/bin/vsgrasp" trials --jobs 1 --trial-timeout 1800 --out "$build/campaign" "${args[@]}" || rc=$?
n=$(find "$reports" -name 'tsan.*' | wc -l)
echo "tsan_trials.sh: campaign exit $rc; $n ThreadSanitizer report file(s) in $reports"
for f in "$reports"/tsan.*; do
  [ -e "$f" ] || continue
  echo "== $f: $(grep -c '^WARNING: ThreadSanitizer' "$f") warning(s)"
  grep -E '^WARNING: ThreadSanitizer|^SUMMARY' "$f" | sort | uniq -c | sort -rn | head -20
done
[ "$rc" -le 1 ] && [ "$n" -eq 0 ]
