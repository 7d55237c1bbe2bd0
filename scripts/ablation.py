#!/usr/bin/env python3
"""Ablation profiles: one method profile with one switch taken from the other.

    scripts/ablation.py --out DIR [--base paper|vsgrasp|both] [--switches A,B] [--config-dir configs]
        [--run "--world paper --method vgg --model-error 40 --jobs 2"] [--vsgrasp build/bin/vsgrasp]

Writes DIR/profiles/BASE+SWITCH.yaml for each switch where the two profiles differ: the
base profile (configs/profiles/BASE.yaml) with that switch set to the other profile's
value, named "BASE+SWITCH" (results.json and report.md say which ran). A switch is a
profile field (track.finger_spaces, servo.law, ...), the camera mount (camera.*, one
switch: its axis and home go together) or the whole perception block (perception: the
paper's 14 perception.yaml fields as a group). With --run, runs `vsgrasp trials` on
each profile (DIR/BASE+SWITCH/) and on the bases, then prints a table of successes and
failure mixes read from each results.json. Nothing is written outside DIR.
"""
import argparse
import copy
import json
import os
import shlex
import subprocess
import sys

import yaml

GROUPS = {"camera": ["camera"], "perception": ["perception"]}  # switches moved as a whole


def switches(a, b):
    """The switches where profiles a and b differ: dotted paths (or group names)."""
    out = []
    for section in sorted(set(a) | set(b)):
        if section == "name":
            continue
        va, vb = a.get(section), b.get(section)
        if section in GROUPS or not isinstance(va, dict) or not isinstance(vb, dict):
            if va != vb:
                out.append(section)
            continue
        for key in sorted(set(va) | set(vb)):
            if va.get(key) != vb.get(key):
                out.append(section + "." + key)
    return out


def with_switch(base, other, switch):
    p = copy.deepcopy(base)
    if "." in switch:
        section, key = switch.split(".", 1)
        p[section][key] = copy.deepcopy(other[section][key])
    else:
        p[switch] = copy.deepcopy(other[switch])
    return p


def load(path):
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        sys.exit(f"ablation: {path}: {e}")


def summary(results_json):
    with open(results_json) as f:
        j = json.load(f)
    rows = {}
    for t in j["trials"]:
        r = rows.setdefault(t["method"], {"n": 0, "ok": 0, "fail": {}})
        r["n"] += 1
        if t["success"]:
            r["ok"] += 1
        else:
            r["fail"][t["outcome"]] = r["fail"].get(t["outcome"], 0) + 1
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="folder for the profiles (and the campaigns with --run)")
    ap.add_argument("--base", choices=["paper", "vsgrasp", "both"], default="both")
    ap.add_argument("--config-dir", default=os.path.join(os.path.dirname(__file__), "..", "configs"))
    ap.add_argument("--switches", help="comma-separated: only these switches (default: every one where they differ)")
    ap.add_argument("--run", help="vsgrasp trials arguments: run a campaign on every profile written")
    ap.add_argument("--vsgrasp", default="vsgrasp", help="the vsgrasp executable (with --run)")
    a = ap.parse_args()
    profiles = {n: load(os.path.join(a.config_dir, "profiles", n + ".yaml")) for n in ("paper", "vsgrasp")}
    bases = ["paper", "vsgrasp"] if a.base == "both" else [a.base]
    os.makedirs(os.path.join(a.out, "profiles"), exist_ok=True)
    written = []
    for base in bases:
        other = profiles["vsgrasp" if base == "paper" else "paper"]
        differ = switches(profiles[base], other)
        wanted = a.switches.split(",") if a.switches else differ
        unknown = [s for s in wanted if s not in differ]
        if unknown:
            sys.exit(f"ablation: --switches {','.join(unknown)}: not a switch where the profiles differ ({', '.join(differ)})")
        for sw in wanted:
            p = with_switch(profiles[base], other, sw)
            p["name"] = f"{base}+{sw}"
            path = os.path.join(a.out, "profiles", p["name"] + ".yaml")
            with open(path, "w") as f:
                f.write(f"# {base}.yaml with {sw} set to the other profile's value (scripts/ablation.py)\n")
                yaml.safe_dump(p, f, sort_keys=False)
            written.append((p["name"], path))
            print(f"wrote {path}")
    if not a.run:
        return 0
    runs = [(b, b) for b in bases] + written
    table = []
    for name, profile in runs:
        out = os.path.join(a.out, name)
        if not os.path.exists(os.path.join(out, "results.json")):
            cmd = [a.vsgrasp, "trials", "--config-dir", a.config_dir, "--profile", profile, "--out", out]
            cmd += shlex.split(a.run)
            print("+ " + " ".join(shlex.quote(c) for c in cmd), flush=True)
            with open(out + ".log", "w") as log:
                if subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT) != 0:
                    print(f"ablation: {name}: vsgrasp trials failed, see {out}.log", file=sys.stderr)
                    continue
        for method, r in summary(os.path.join(out, "results.json")).items():
            fails = ", ".join(f"{n} {o}" for o, n in sorted(r["fail"].items(), key=lambda x: -x[1])) or "-"
            table.append(f"| {name} | {method} | {r['ok']}/{r['n']} ({100 * r['ok'] / r['n']:.0f} %) | {fails} |")
    print("| profile | method | success | failures |\n|---|---|---|---|")
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
