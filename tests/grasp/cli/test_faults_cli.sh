#!/usr/bin/env bash
# Fault injection from the command line (issue 18): `vsgrasp grasp/trials --faults SPEC`,
# grasp.yaml's `faults`, the watchdog's stop in the run record, bad SPECs named, and
# `vsgrasp bench faults` on one seed. Every faulted trial here loses all its frames, so
# the watchdog ends it 0.5 s into the simulation.
# Usage: test_faults_cli.sh VSGRASP_BINARY SOURCE_DIR
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

check bad-name 1 "faults: 'drip=0.3': unknown fault 'drip'" -- "$bin" grasp --faults drip=0.3 --out "$tmp/bad"
check bad-range 1 "faults: 'drop=2': probability 2 outside \[0, 1\]" -- "$bin" trials --faults drop=2 --trials 1 --out "$tmp/bad"
check bad-twice 1 "'drop' is given twice" -- "$bin" bench faults --faults drop=0.1,drop=0.2 --out "$tmp/bad"
[ ! -e "$tmp/bad" ] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL bad-spec: wrote $tmp/bad"; }

# All frames lost: stopped by the watchdog within one control period, told in result.json and the run log.
check grasp-watchdog 4 "outcome: stopped by watchdog.*faults drop=1:0" -- \
  bash -c "set -o pipefail; \"$bin\" grasp --faults drop=1 --seed 1 --no-clouds --quiet --out \"$tmp/g1\" | tr '\n' ' '"
if python3 - "$tmp/g1" <<'PY'
import json, sys, os
d = sys.argv[1]
r = json.load(open(os.path.join(d, "result.json")))
assert r["outcome"] == "stopped by watchdog" and not r["success"], r
assert r["faults"] == "drop=1:0" and r["workspace_violations"] == 0 and r["watchdog_s"] == 0.5, r
assert r["faults_injected"]["dropped"] == r["faults_injected"]["frames"] > 0, r["faults_injected"]
assert r["error"].startswith("watchdog: no valid frame"), r["error"]
w = r["watchdog"]
assert w["last_valid_frame_s"] == 0 and 0.5 <= w["stop_s"] < 0.5 + 0.035, w
steps = [json.loads(l) for l in open(os.path.join(d, "run_log.jsonl"))]
assert all(s["frame"] == "dropped" for s in steps), steps[0]
assert steps[-1]["watchdog_stop"] and steps[-1]["t"] == w["stop_s"], steps[-1]
assert not any(s.get("watchdog_stop") for s in steps[:-1])
assert json.load(open(os.path.join(d, "run.json")))["faults"] == "drop=1:0"
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL grasp-watchdog-record"; fi

# grasp.yaml's faults apply when --faults is not given; --faults none overrides them.
mkdir -p "$tmp/cfg"; cp -r "$src"/configs/. "$tmp/cfg/"
sed -i 's/^faults: "" /faults: "drop=1" /' "$tmp/cfg/grasp.yaml"
grep -q '^faults: "drop=1"' "$tmp/cfg/grasp.yaml" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL config-edit: grasp.yaml's faults line changed"; }
check config-faults 4 "stopped by watchdog" -- "$bin" grasp --config-dir "$tmp/cfg" --seed 1 --no-clouds --quiet --out "$tmp/g2"
check config-faults-json 0 '"faults": "drop=1:0"' -- cat "$tmp/g2/result.json"
check config-faults-none 0 '"faults": ""' -- bash -c "\"$bin\" grasp --config-dir \"$tmp/cfg\" --faults none --seed 1 --no-clouds --quiet --out \"$tmp/g3\" >/dev/null; cat \"$tmp/g3/result.json\""
check config-faults-none-outcome 0 '"outcome": "object not touched"' -- cat "$tmp/g3/result.json"
sed -i 's/^faults: "drop=1" /faults: "drop=3" /' "$tmp/cfg/grasp.yaml"
check config-bad-faults 1 "grasp.yaml.*faults.*probability 3" -- "$bin" grasp --config-dir "$tmp/cfg" --out "$tmp/bad"

# trials: the SPEC recorded in results.json and report.md, the watchdog's stop in the table.
check trials-faults 0 "faults injected: .drop=1:0.*Stopped by watchdog.*Safety: 0 pose command" -- \
  bash -c "set -o pipefail; \"$bin\" trials --method vgg --trials 1 --faults drop=1 --out \"$tmp/camp\" | tr '\n' ' '"
if python3 - "$tmp/camp" <<'PY'
import json, sys, os
r = json.load(open(os.path.join(sys.argv[1], "results.json")))
assert r["faults"] == "drop=1:0", r.get("faults")
t = r["trials"][0]
assert t["outcome"] == "stopped by watchdog" and t["workspace_violations"] == 0, t
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL trials-faults-json"; fi
check report-faults 0 "Stopped by watchdog" -- "$bin" report "$tmp/camp"

# bench faults: figures from the run records, the check passed.
check bench-faults 0 "\| drop_1 \| .drop=1:0. \| 1 \| 0 \(0 %\) \| 0 \| 0 \| 1 \| 0\.[0-9]+ \([0-9.]+ ms\) \| 1 stopped by watchdog \| ok \|" -- \
  "$bin" bench faults --seeds 1 --faults drop=1 --out "$tmp/bench"
check bench-faults-json 0 '"watchdog_stops": 1' -- cat "$tmp/bench/bench_faults.json"

echo "cli.faults: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
