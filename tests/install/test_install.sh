#!/usr/bin/env bash
# Installs the current build into a fresh prefix, builds tests/install/consumer
# against it, runs the consumer and the installed tools (no env vars, then from
# a moved prefix) and checks that no source or build path is in the binaries.
# Usage: test_install.sh CMAKE BUILD_DIR SOURCE_DIR WORK_DIR LIBDIR [LAUNCHER [SANITIZE]]
set -u
cmake="$1"; build="$2"; src="$3"; work="$4"; libdir="$5"; launcher="${6:-}"; sanitize="${7:-OFF}"
pass=0; fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL $*"; }
check() {  # check NAME EXPECTED_EXIT PATTERN -- command...
  local name="$1" want="$2" pattern="$3"; shift 4
  local out; out="$("$@" 2>&1)"; local rc=$?
  if [ "$rc" -eq "$want" ] && grep -qE -- "$pattern" <<<"$out"; then ok; else
    bad "$name: exit $rc (want $want), output:"; echo "$out" | tail -20; fi
}
unset VSGRASP_CONFIG_DIR VSGRASP_MODULE_DIR
rm -rf "$work"; mkdir -p "$work/out"
prefix="$work/prefix"

"$cmake" --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1 || { echo "cmake --install failed:"; tail -20 "$work/install.log"; exit 1; }
for f in bin/vsgrasp bin/vsgrasp-viewer "$libdir"/vsgrasp/vsgrasp_image_codecs.so "$libdir"/vsgrasp/vsgrasp_pcl_peer.so \
         "$libdir"/cmake/vsgrasp/vsgrasp-config.cmake "$libdir"/cmake/vsgrasp/vsgrasp-config-version.cmake \
         include/vsgrasp/version.h include/vsgrasp/clouds/config.h include/vsgrasp/perception/roi_extractor.h \
         share/vsgrasp/configs/perception.yaml share/vsgrasp/configs/sim/grasp_scene.xml; do
  if [ -e "$prefix/$f" ]; then ok; else bad "not installed: $f"; fi
done
for l in clouds perception drivers grasp viewer; do
  if compgen -G "$prefix/$libdir/libvsgrasp_$l.*" >/dev/null; then ok; else bad "not installed: libvsgrasp_$l"; fi
done
# The binaries hold no path of the source or build tree (configs and modules
# are found relative to the executable).
# Not in a sanitizer build: gcc 12 writes UBSan's and ASan's source locations with
# the full path of each header, which -ffile-prefix-map does not reach (such a
# build is for testing, never installed for use).
if [ "$sanitize" = ON ]; then
  echo "skipped the source-path check: a sanitizer build (VSGRASP_SANITIZE=ON) holds its headers' paths in the sanitizers' source locations"
else
  for b in bin/vsgrasp bin/vsgrasp-viewer; do
    n=$(strings "$prefix/$b" | grep -cF -e "$src" -e "$build")
    if [ "$n" -eq 0 ]; then ok; else bad "$b holds $n strings with $src or $build"; fi
  done
fi

# The consumer project: find_package(vsgrasp), a frame -> ROIs.
t0=$(date +%s)
"$cmake" -S "$src/tests/install/consumer" -B "$work/consumer-build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" ${launcher:+-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher"} >"$work/consumer.log" 2>&1 &&
  "$cmake" --build "$work/consumer-build" >>"$work/consumer.log" 2>&1
rc=$?
echo "consumer configure + build: $(( $(date +%s) - t0 )) s"
if [ "$rc" -ne 0 ]; then bad "consumer build (exit $rc):"; tail -30 "$work/consumer.log"; else
  check consumer 0 "consumer: vsgrasp [0-9.]+, 3 ROIs from 640x480 frame, png pair 640x480, EIGEN_HAS_CXX17_OVERALIGN=0" -- \
    "$work/consumer-build/consumer" "$work/out"
fi

# The installed tools with no env vars, run from elsewhere, then from a moved prefix.
cd "$work"
check version 0 "^vsgrasp [0-9]+\.[0-9]+\.[0-9]+" -- "$prefix/bin/vsgrasp" --version
check viewer-version 0 "^vsgrasp-viewer [0-9]+\.[0-9]+" -- "$prefix/bin/vsgrasp-viewer" --version
check demo 0 "demo: [0-9]+ superpixels, 3 ROIs" -- "$prefix/bin/vsgrasp" demo --no-sim --out "$work/demo"
mv "$prefix" "$work/moved"; prefix="$work/moved"
check moved-help 0 "$prefix/share/vsgrasp/configs" -- "$prefix/bin/vsgrasp" segment --help
check moved-segment 0 "roi 3:" -- "$prefix/bin/vsgrasp" segment "$work/demo/frame.pcd"
check moved-info-png 0 "PNG pair" -- "$prefix/bin/vsgrasp" info "$work/demo/frame"
check env-config-dir 0 "roi 3:" -- env VSGRASP_CONFIG_DIR="$prefix/share/vsgrasp/configs" "$prefix/bin/vsgrasp" segment "$work/demo/frame.pcd"
check env-config-dir-missing 1 "VSGRASP_CONFIG_DIR=$work/none: not a folder" -- \
  env VSGRASP_CONFIG_DIR="$work/none" "$prefix/bin/vsgrasp" segment "$work/demo/frame.pcd"
mkdir -p "$work/lonely/bin"; cp "$prefix/bin/vsgrasp" "$work/lonely/bin/"
check no-configs 1 "vsgrasp: error: no configs folder: .*$work/lonely/share/vsgrasp/configs does not exist" -- \
  "$work/lonely/bin/vsgrasp" segment "$work/demo/frame.pcd"
check no-module 1 "vsgrasp_image_codecs.so: module not found .*$work/lonely/lib/vsgrasp/vsgrasp_image_codecs.so" -- \
  env VSGRASP_CONFIG_DIR="$prefix/share/vsgrasp/configs" "$work/lonely/bin/vsgrasp" info "$work/demo/frame"

echo "install checks: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
