#!/usr/bin/env bash
# `vsgrasp session` (the online camera-arm calibration over consecutive grasps): its JSON,
# the calibration file it writes and a session that starts from it, and bad options named.
# Usage: test_session_cli.sh VSGRASP_BINARY
set -u
bin="$1"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

check bad-bump 1 "--bump 3x: expected TRIAL:MM" -- "$bin" session --bump 3x --out "$tmp/bad"
check bad-bump-trial 1 "--bump 0:20: TRIAL must be >= 1" -- "$bin" session --bump 0:20 --out "$tmp/bad"
check bad-rot 1 "--model-error-rot: must be in \[0, 30\]" -- "$bin" session --model-error-rot 45 --out "$tmp/bad"
check bad-file 1 "no_such.yaml" -- "$bin" session --calibration "$tmp/no_such.yaml" --out "$tmp/bad"
[ ! -e "$tmp/bad" ] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL bad-options: wrote $tmp/bad"; }

# Two VGG grasps learning online, the camera bumped before the second: every field of every trial.
check online 0 '"model_error_deg": 2' -- bash -c "\"$bin\" session --trials 2 --seed 2 --bump 2:20 --json --out \"$tmp/s1\" > \"$tmp/s1.json\"; cat \"$tmp/s1.json\""
if python3 - "$tmp/s1.json" "$tmp/s1" <<'PY'
import json, os, sys
j = json.load(open(sys.argv[1]))
assert j["model_error_mm"] == 40 and j["model_error_deg"] == 2, j
assert j == json.load(open(os.path.join(sys.argv[2], "session.json"))), "stdout and session.json differ"
t = j["trials"]
assert len(t) == 2, t
for x in t:
    for k in ("outcome", "success", "task_time_s", "corrections", "calibration_error_mm", "calibration_error_deg",
              "calibration_std_mm", "calibration_std_deg"):
        assert k in x, (k, x)
assert t[0]["calibration_used"] is False  # nothing learnt before the first grasp
assert t[0]["calibration_samples"] > 0, t[0]
assert t[0]["calibration_std_mm"] > 0 and t[0]["calibration_error_mm"] >= 0, t[0]
assert os.path.exists(os.path.join(sys.argv[2], "calibration.yaml"))
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL online-json"; fi

# NVGG from that file: it only uses it (no gripper to learn from, no file written).
check nvgg-file 0 '"calibration": ".*calibration.yaml"' -- bash -c "\"$bin\" session --method nvgg --trials 1 --seed 2 --calibration \"$tmp/s1/calibration.yaml\" --json --out \"$tmp/s2\""
[ ! -e "$tmp/s2/calibration.yaml" ] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL nvgg-file: wrote a calibration"; }
check none 0 '"calibration_error_mm": null' -- "$bin" session --trials 1 --seed 2 --calibration none --json --out "$tmp/s3"
# A calibration file with a field spoilt is refused, naming it.
sed 's/^translation_m:/translation:/' "$tmp/s1/calibration.yaml" > "$tmp/spoilt.yaml"
check spoilt-file 1 "translation_m" -- "$bin" session --calibration "$tmp/spoilt.yaml" --trials 1 --out "$tmp/s4"

echo "session cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
