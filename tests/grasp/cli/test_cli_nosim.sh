#!/usr/bin/env bash
# A vsgrasp built with VSGRASP_WITH_SIM=OFF: the file and dataset commands
# work, the simulation's commands say why they cannot run, and nothing in the
# build reached a MuJoCo header or links libmujoco.
# Usage: test_cli_nosim.sh VSGRASP_BINARY VIEWER_BINARY BUILD_DIR
set -u
bin="$1"; viewer="$2"; build="$3"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

check demo-no-sim 0 "demo: [0-9]+ superpixels, 3 ROIs" -- "$bin" demo --out "$tmp/demo" --no-sim
check demo-sim-refused 1 "VSGRASP_WITH_SIM=ON" -- "$bin" demo --out "$tmp/demo2"
check segment 0 "roi 3:" -- "$bin" segment "$tmp/demo/frame.pcd" --out "$tmp/seg"
check info 0 '"width": 640' -- "$bin" info "$tmp/demo/frame.pcd" --json
check grasp-refused 1 "built without the MuJoCo simulation" -- "$bin" grasp
check session-refused 1 "built without the MuJoCo simulation" -- "$bin" session
check sim-refused 1 "built without the MuJoCo simulation" -- "$bin" sim snapshot --out "$tmp/x"
check bench-perception-refused 1 "built without the MuJoCo simulation" -- "$bin" bench perception
check record-sim-refused 1 "VSGRASP_WITH_SIM=OFF" -- "$bin" record --source sim --out "$tmp/rec"
check record-dataset 0 "recorded 1 frames" -- "$bin" record --source "$tmp/demo/frame.pcd" --frames 1 --out "$tmp/rec2"
if command -v xvfb-run >/dev/null; then
  check viewer-sim-refused 1 "without the MuJoCo simulation" -- xvfb-run -a "$viewer" sim --screenshot "$tmp/v.png"
  check viewer-pcd 0 "" -- xvfb-run -a "$viewer" "$tmp/demo/frame.pcd" --screenshot "$tmp/v.png"
  if [ -s "$tmp/v.png" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL viewer-pcd wrote no PNG"; fi
else
  echo "SKIP viewer checks: xvfb-run not installed"
fi

# No translation unit of this build included a MuJoCo header (the compilers'
# dependency files list every header read), and no binary links libmujoco.
deps="$(find "$build" -name '*.o.d' -o -name 'compiler_depend.make' | wc -l)"
if [ "$deps" -gt 10 ] && ! find "$build" \( -name '*.o.d' -o -name 'compiler_depend.make' \) -print0 | xargs -0 grep -l -i "mujoco" >/dev/null 2>&1; then
  pass=$((pass + 1))
else
  fail=$((fail + 1)); echo "FAIL no-mujoco-header: $deps dependency files; these mention mujoco:"
  find "$build" \( -name '*.o.d' -o -name 'compiler_depend.make' \) -print0 | xargs -0 grep -l -i mujoco | head
fi
if ldd "$bin" "$viewer" | grep -qi mujoco; then
  fail=$((fail + 1)); echo "FAIL no-libmujoco: $(ldd "$bin" "$viewer" | grep -i mujoco)"
else
  pass=$((pass + 1))
fi
echo "nosim cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
