#!/usr/bin/env bash
# Runs the vsgrasp tool as a user would and checks exit codes and messages.
# Usage: test_cli.sh VSGRASP_BINARY SHARED_DATA_DIR SOURCE_DIR
set -u
bin="$1"; data="$2"; src="$3"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
check() {  # check NAME EXPECTED_EXIT PATTERN -- command...
  local name="$1" want="$2" pattern="$3"; shift 4
  local out; out="$("$@" 2>&1)"; local rc=$?
  if [ "$rc" -eq "$want" ] && grep -qE -- "$pattern" <<<"$out"; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1)); echo "FAIL $name: exit $rc (want $want), output:"; echo "$out" | head -20
  fi
}

check help 0 "info" -- "$bin" --help
check no-subcommand 106 "subcommand" -- "$bin"
check demo 0 "wrote" -- "$bin" demo --out "$tmp/demo"
check info-demo-pcd 0 '"width": 640' -- "$bin" info "$tmp/demo/frame.pcd" --json
check info-demo-pair 0 "PNG pair" -- "$bin" info "$tmp/demo/frame"
check info-demo-fx 0 '"fx": 52[45]\.' -- "$bin" info "$tmp/demo/frame.pcd" --json
head -c 3000 "$tmp/demo/frame.pcd" > "$tmp/cut.pcd"
check truncated-pcd 1 "cut.pcd" -- "$bin" info "$tmp/cut.pcd"
check missing-path 1 "nowhere" -- "$bin" info "$tmp/nowhere"
printf 'not an image' > "$tmp/demo/frame/depth.png"
check corrupt-depth-png 1 "depth.png" -- "$bin" info "$tmp/demo/frame"

if [ -f "$data/pcl/milk_cartoon_all_small_clorox.pcd" ]; then
  out="$("$bin" info "$data/pcl/milk_cartoon_all_small_clorox.pcd" --json)"
  if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["width"] == 640 and j["height"] == 480 and j["organized"] is True, j
assert 520 <= j["fx"] <= 580 and 520 <= j["fy"] <= 580, j
assert 0.7 < j["valid_fraction"] < 0.9, j
for k in ("depth_min_m", "depth_median_m", "depth_max_m", "cx", "cy"):
    assert isinstance(j[k], float), k
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL milk-cartoon-json: $out"; fi
else
  echo "skip: $data/pcl/milk_cartoon_all_small_clorox.pcd not found (shared data absent)"
fi

# README's second command must be what CI runs.
readme_test="$(grep -m1 -A0 -E '^(\./)?scripts/test\.sh' "$src/README.md" || true)"
if [ -n "$readme_test" ] && grep -qF "$readme_test" "$src/.ci/run"; then pass=$((pass + 1));
else fail=$((fail + 1)); echo "FAIL readme-ci: README test command '$readme_test' not found in .ci/run"; fi

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
