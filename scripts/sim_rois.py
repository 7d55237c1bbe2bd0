#!/usr/bin/env python3
"""Scores `vsgrasp segment` on simulated frames against the simulation's ground truth.

For each seed: `vsgrasp sim snapshot` (which writes objects.yaml: every placed
object's cylinder in the camera frame and the fraction of it the camera sees),
then `vsgrasp segment --json` on its frame.pcd. A ROI belongs to an object when
its centroid lies in the object's cylinder grown by --tolerance-m (sideways and
along the axis); the object is *found* when exactly one object claims that ROI.
An object counts as *visible* when at least --min-visible of its camera-facing
surface is seen. ROIs that belong to no object are *other*; an other ROI whose
centroid is more than --tolerance-m below the table plane (through the objects'
bases) is a *floor* ROI.

  scripts/sim_rois.py [--seeds 1-16] [--bin build/bin/vsgrasp] [--out DIR]
                      [-- SNAPSHOT_ARGS... [-- SEGMENT_ARGS...]]
Defaults: the D4xx scene, sensor and three objects of docs/results; segment with
--camera-profile realsense_d4xx. Prints one line per seed and a table; --json
writes the figures. Exit 1 when a command fails (its stderr is shown).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_SNAPSHOT = ["--scene", os.path.join(HERE, "configs/sim/d4xx_table_scene.xml"), "--sensor", "d4xx",
                    "--object", "water_bottle,soda_can,coffee_can"]
DEFAULT_SEGMENT = ["--camera-profile", "realsense_d4xx"]


def parse_seeds(text):
    seeds = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        seeds += list(range(int(a), int(b or a) + 1))
    return seeds


def read_objects(path):
    """objects.yaml as written by `sim snapshot` (a fixed, flat layout)."""
    objects, cur = [], None
    try:
        lines = open(path).read().splitlines()
    except OSError as e:
        sys.exit(f"{path}: cannot read: {e.strerror}")
    for n, line in enumerate(lines, 1):
        line = line.split("#", 1)[0].rstrip()
        if not line.strip() or line.strip() == "objects:":
            continue
        key, _, value = line.strip().lstrip("- ").partition(":")
        value = value.strip()
        if line.strip().startswith("- "):
            cur = {}
            objects.append(cur)
        if cur is None:
            sys.exit(f"{path}:{n}: '{key}' outside an object")
        try:
            if value.startswith("["):
                cur[key] = [float(x) for x in value.strip("[]").split(",")]
                if len(cur[key]) != 3:
                    raise ValueError
            elif key == "name":
                cur[key] = value
            else:
                cur[key] = float(value)
        except ValueError:
            sys.exit(f"{path}:{n}: '{key}' is not a number or a 3-vector: {value}")
    for o in objects:
        for k in ("name", "base_m", "axis", "radius_m", "height_m", "visible_fraction"):
            if k not in o:
                sys.exit(f"{path}: object without '{k}'")
    return objects


def along_and_across(obj, p):
    """p's height along the object's axis above its base, and its distance from the axis."""
    w = [a - b for a, b in zip(p, obj["base_m"])]
    t = sum(a * b for a, b in zip(w, obj["axis"]))
    r = sum((a - t * b) ** 2 for a, b in zip(w, obj["axis"])) ** 0.5
    return t, r


def claims(obj, centroid, tol):
    t, r = along_and_across(obj, centroid)
    return -tol <= t <= obj["height_m"] + tol and r <= obj["radius_m"] + tol


def score_seed(objects, rois, tol):
    found = {o["name"]: False for o in objects}
    other = floor = 0
    for roi in rois:
        c = roi["centroid_m"]
        owners = [o for o in objects if claims(o, c, tol)]
        if len(owners) == 1:
            found[owners[0]["name"]] = True
        elif not owners:
            other += 1
            if all(along_and_across(o, c)[0] < -tol for o in objects):
                floor += 1
    return found, other, floor


def run(cmd):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        sys.exit(f"sim_rois: cannot run {cmd[0]}: {e.strerror}")
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        sys.exit(f"sim_rois: failed ({p.returncode}): {' '.join(cmd)}")
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1-16")
    ap.add_argument("--bin", default=os.path.join(HERE, "build/bin/vsgrasp"))
    ap.add_argument("--out", help="keep each seed's snapshot and segment output here")
    ap.add_argument("--tolerance-m", type=float, default=0.02)
    ap.add_argument("--min-visible", type=float, default=0.5)
    ap.add_argument("--json", help="write the figures to this file")
    args, rest = ap.parse_known_args()
    if rest and rest[0] == "--":
        rest = rest[1:]
    snap_args, seg_args = DEFAULT_SNAPSHOT, DEFAULT_SEGMENT
    if rest:
        i = rest.index("--") if "--" in rest else len(rest)
        snap_args, seg_args = rest[:i], (rest[i + 1:] if i < len(rest) else DEFAULT_SEGMENT)
    out = args.out or tempfile.mkdtemp(prefix="sim_rois.")
    totals, per_seed = {}, []
    for seed in parse_seeds(args.seeds):
        d = os.path.join(out, f"seed{seed}")
        run([args.bin, "sim", "snapshot", "--seed", str(seed), "--out", d] + snap_args)
        objects = read_objects(os.path.join(d, "objects.yaml"))
        seg = json.loads(run([args.bin, "segment", "--json", "--out", os.path.join(d, "segment"),
                              os.path.join(d, "frame.pcd")] + seg_args))
        found, other, floor = score_seed(objects, seg["rois"], args.tolerance_m)
        row = {"seed": seed, "rois": len(seg["rois"]), "other": other, "floor": floor, "objects": {}}
        for o in objects:
            vis = o["visible_fraction"] >= args.min_visible
            t = totals.setdefault(o["name"], {"found": 0, "visible": 0, "found_visible": 0, "seeds": 0})
            t["seeds"] += 1
            t["found"] += found[o["name"]]
            t["visible"] += vis
            t["found_visible"] += found[o["name"]] and vis
            row["objects"][o["name"]] = {"found": found[o["name"]], "visible_fraction": o["visible_fraction"]}
        per_seed.append(row)
        print(f"seed {seed}: {len(seg['rois'])} ROIs, other {other}, floor {floor}; " +
              ", ".join(f"{n} {'found' if v['found'] else 'MISSED'} ({100 * v['visible_fraction']:.0f} % seen)"
                        for n, v in row["objects"].items()), flush=True)
    print(f"\n{'object':<16} {'found':>9} {'visible':>9} {'found of visible':>17}")
    for n, t in totals.items():
        print(f"{n:<16} {t['found']:>4} / {t['seeds']:<2} {t['visible']:>4} / {t['seeds']:<2} "
              f"{t['found_visible']:>9} / {t['visible']}")
    print(f"other ROIs {sum(r['other'] for r in per_seed)}, floor ROIs {sum(r['floor'] for r in per_seed)}"
          f" over {len(per_seed)} frames (outputs in {out})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"totals": totals, "seeds": per_seed, "tolerance_m": args.tolerance_m,
                       "min_visible": args.min_visible}, f, indent=1)


if __name__ == "__main__":
    main()
