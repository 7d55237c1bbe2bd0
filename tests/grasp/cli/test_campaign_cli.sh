#!/usr/bin/env bash
# Campaigns from the command line: `vsgrasp trials` (smoke campaigns of both methods,
# shards merged, the paper profile), `report` and their bad input. Each trial is a
# `vsgrasp grasp` process; this suite is labelled `campaign` and the sanitizer stage
# leaves it out (scripts/test.sh): the trial path runs under ASan there in cli.suite
# and the grasp tests, and the campaign's own code (plan, merge, report) in test_campaign.
# Usage: test_campaign_cli.sh VSGRASP_BINARY SOURCE_DIR
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

# trials: a 3-trial smoke campaign (both methods, 2 jobs); the same campaign in two
# shards, merged, must give the same trials; report regenerates the same table.
out="$("$bin" trials --method both --trials 3 --jobs 2 --out "$tmp/camp" --json 2>"$tmp/camp.err")"; rc=$?
if [ "$rc" -le 1 ] && python3 - "$out" "$tmp/camp" <<'PY'
import json, sys, os
s = json.loads(sys.argv[1])
d = sys.argv[2]
assert set(s["methods"]) == {"vgg", "nvgg"}, s
for m in s["methods"].values():
    assert m["trials"] == 3 and sum(m["outcomes"].values()) == 3, m
    assert 0 <= m["success_rate"] <= 1 and 0 <= m["not_touched_rate"] <= m["success_rate"], m
assert s["model_error_mm"] == 0 and s["wall_s"] > 0, s
r = json.load(open(os.path.join(d, "results.json")))
assert len(r["trials"]) == 6 and {t["seed"] for t in r["trials"]} == {1, 2, 3}, r["trials"]
for f in ("report.md", "convergence_time.png", "outcomes.png"):
    assert os.path.getsize(os.path.join(d, f)) > 0, f
for t in r["trials"]:
    assert os.path.exists(os.path.join(d, "trials", "%s_%s_%03d_seed%d" % (t["object"], t["method"], t["index"], t["seed"]), "run_log.jsonl")), t
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL trials-smoke (exit $rc): $out"; tail -5 "$tmp/camp.err"; fi
grep -q "ETA" "$tmp/camp.err" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL trials-progress: no ETA in progress lines"; }
"$bin" trials --method both --trials 3 --shard 1/2 --out "$tmp/s1" >/dev/null 2>&1
"$bin" trials --method both --trials 3 --shard 2/2 --out "$tmp/s2" >/dev/null 2>&1
check trials-merge 0 "Grasping results by method" -- "$bin" trials merge "$tmp/s1" "$tmp/s2" --out "$tmp/merged"
if python3 - "$tmp/camp/results.json" "$tmp/merged/results.json" "$tmp/s1/results.json" <<'PY'
import json, sys
def trials(f):
    return [{k: v for k, v in t.items() if k != "wall_s"} for t in json.load(open(f))["trials"]]
one, merged, s1 = trials(sys.argv[1]), trials(sys.argv[2]), trials(sys.argv[3])
assert [(t["method"], t["index"]) for t in s1] == [("nvgg", 0), ("nvgg", 2), ("vgg", 0), ("vgg", 2)], s1
for a, b in zip(one, merged):
    assert a == b, {k: (a[k], b.get(k)) for k in a if a[k] != b.get(k)}
assert len(one) == len(merged), (len(one), len(merged))
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL trials-shard-merge: shards merged differ from one run (above)"; fi
cp "$tmp/camp/report.md" "$tmp/report_before.md"; rm "$tmp/camp/outcomes.png"
check report 0 "\\*\\*VGG\\*\\*" -- "$bin" report "$tmp/camp"
if cmp -s "$tmp/report_before.md" "$tmp/camp/report.md" && [ -s "$tmp/camp/outcomes.png" ]; then pass=$((pass + 1));
else fail=$((fail + 1)); echo "FAIL report: report.md differs or outcomes.png not rewritten"; fi
check trials-bad-shard 1 "--shard '3/2'" -- "$bin" trials --trials 2 --shard 3/2 --out "$tmp/bad"
check trials-unknown-object 1 "teapot" -- "$bin" trials --trials 2 --object teapot --out "$tmp/bad"
check trials-merge-overlap 1 "appears twice" -- "$bin" trials merge "$tmp/s1" "$tmp/s1" --out "$tmp/bad"
check trials-merge-other 1 "not of the same campaign" -- "$bin" trials merge "$tmp/s1" "$src/tests/grasp/data/table2_results.json" --out "$tmp/bad"
check report-missing 1 "nowhere: cannot open campaign results" -- "$bin" report "$tmp/nowhere"
head -c 200 "$tmp/camp/results.json" > "$tmp/cut.json"
check report-truncated 1 "cut.json: not valid JSON" -- "$bin" report "$tmp/cut.json"

# Method profiles: the default campaign above is recorded as vsgrasp; a 3-trial smoke
# campaign with the paper's method, given as a path to its file (what an ablation script
# does), is recorded under the file's name; unknown profiles and bad fields fail naming them.
out="$("$bin" trials --profile "$src/configs/profiles/paper.yaml" --method both --trials 3 --jobs 2 --out "$tmp/camp_paper" --json 2>"$tmp/camp_paper.err")"; rc=$?
if [ "$rc" -le 1 ] && python3 - "$out" "$tmp/camp" "$tmp/camp_paper" <<'PY'
import json, sys, os
s = json.loads(sys.argv[1])
assert s["profile"] == "paper", s
for m in s["methods"].values():
    assert m["trials"] == 3 and sum(m["outcomes"].values()) == 3, m
for d, name in ((sys.argv[2], "vsgrasp"), (sys.argv[3], "paper")):
    assert json.load(open(os.path.join(d, "results.json")))["profile"] == name, d
    assert "method profile " + name in open(os.path.join(d, "report.md")).read(), d
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL trials-profile-paper (exit $rc): $out"; tail -5 "$tmp/camp_paper.err"; fi

echo "cli.campaign: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
