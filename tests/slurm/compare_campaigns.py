#!/usr/bin/env python3
"""Checks that a campaign merged from shards equals the same campaign run in one go.

Usage: compare_campaigns.py MERGED/results.json LOCAL/results.json TRIALS METHOD
Trials are deterministic per seed, so every per-trial figure must be equal;
only wall-clock times (and the shard label) may differ. Exit 1 naming each
difference.
"""
import json
import sys

# Per-trial fields that depend on the machine's load, not on the seed.
WALL_CLOCK = {"wall_s"}
CAMPAIGN_FIELDS = ("format", "object", "objects", "world", "distractors", "methods", "model_error_mm", "trials_per_method", "seed", "version")


def load(path):
    with open(path) as f:
        return json.load(f)


def main():
    merged_path, local_path, trials, method = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    merged, local = load(merged_path), load(local_path)
    problems = []
    for k in CAMPAIGN_FIELDS:
        if merged.get(k) != local.get(k):
            problems.append(f"campaign field {k}: merged {merged.get(k)!r}, local {local.get(k)!r}")
    if merged.get("shard") != "merged":
        problems.append(f"merged results.json has shard {merged.get('shard')!r}, not 'merged'")
    if local.get("methods") != [method] or local.get("trials_per_method") != trials:
        problems.append(f"local campaign is not {trials} {method} trials: {local.get('methods')}, {local.get('trials_per_method')}")

    def by_key(r, name):
        out = {}
        for t in r.get("trials", []):
            key = (t.get("object", ""), t["method"], t["index"])
            if key in out:
                problems.append(f"{name}: trial {key} twice")
            out[key] = t
        return out

    m, l = by_key(merged, "merged"), by_key(local, "local")
    if len(l) != trials:
        problems.append(f"local run has {len(l)} trials, expected {trials}")
    for key in sorted(set(m) | set(l)):
        if key not in m:
            problems.append(f"trial {key}: missing from the merged shards")
            continue
        if key not in l:
            problems.append(f"trial {key}: in the merged shards only")
            continue
        a, b = m[key], l[key]
        if b["outcome"] == "error":  # equal errors would prove nothing
            problems.append(f"trial {key} (seed {b['seed']}) is an error locally: {b.get('error', '')}")
        for f in sorted((set(a) | set(b)) - WALL_CLOCK):
            if a.get(f) != b.get(f):
                problems.append(f"trial {key} seed {b.get('seed')}: {f} merged {a.get(f)!r}, local {b.get(f)!r}")
    for p in problems:
        print("DIFF " + p)
    if problems:
        return 1
    outcomes = ", ".join(f"seed {l[k]['seed']}: {l[k]['outcome']}" for k in sorted(l))
    print(f"merged shards equal the local run ({len(l)} trials; {outcomes})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
