#!/usr/bin/env python3
"""Detection on recorded mOSD frames: hits and misses of `vsgrasp detect`.

Leave-one-out over the frames where the object appears: the database is built
(`db build --label`) from the object's labelled points in all the other
frames, and `detect` runs on the held-out frame. A frame is a hit when a
detection's ROI lies on the object's labelled points (IoU >= 0.5, or >= 80 %
of the ROI on them: a partial view); a detection elsewhere is a false one.
Frames without the object are run against the database of all its frames:
any detection there is a false positive.

With --upsample or --test-object the configs are copied to a temporary folder
and changed there: `features.upsample` set (SURF on the doubled ROI image, for
database and detection alike), or OBJECT added to objects.yaml with the given
size (an object the simulation must not build, such as mOSD's cookie tin).
The time SURF took per ROI (`detect`'s features time over its ROIs on the
held-out frames, the least of --time-runs runs of each) is printed at the end.

Usage: mosd_detection.py VSGRASP MOSD_DIR OBJECT FRAME:LABEL... [--negatives N...] [--config-dir D]
                         [--upsample true|false] [--test-object DIAMETER_M HEIGHT_M] [--time-runs N]
"""
import argparse, json, os, re, shutil, statistics, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("vsgrasp"); ap.add_argument("mosd"); ap.add_argument("object")
ap.add_argument("present", nargs="+", help="learnN:LABEL, the object's label in that frame")
ap.add_argument("--negatives", nargs="*", default=[], help="learnN frames without the object")
ap.add_argument("--config-dir", default=None)
ap.add_argument("--upsample", choices=["true", "false"], default=None, help="features.upsample for this run")
ap.add_argument("--test-object", nargs=2, type=float, metavar=("DIAMETER_M", "HEIGHT_M"), default=None,
                help="add OBJECT to objects.yaml with this size")
ap.add_argument("--time-runs", type=int, default=1, help="detect runs per held-out frame for the SURF time")
a = ap.parse_args()
tmp = tempfile.mkdtemp()
config_dir = a.config_dir
if a.upsample or a.test_object:
    src = config_dir or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs")
    config_dir = os.path.join(tmp, "configs")
    shutil.copytree(src, config_dir)
if a.upsample:
    path = os.path.join(config_dir, "perception.yaml")
    text, n = re.subn(r"^(  upsample: *)(true|false)", r"\g<1>" + a.upsample, open(path).read(), flags=re.M)
    if n != 1: sys.exit("%s: expected one 'features.upsample' line, found %d" % (path, n))
    open(path, "w").write(text)
if a.test_object:
    with open(os.path.join(config_dir, "objects.yaml"), "a") as f:
        f.write("  - name: %s\n    diameter_m: %g\n    height_m: %g\n    mass_kg: 0.3\n    colour: test-only entry\n"
                % (a.object, a.test_object[0], a.test_object[1]))
cfg = ["--config-dir", config_dir] if config_dir else []
pcd = lambda n: os.path.join(a.mosd, n + ".pcd")
present = [p.split(":") for p in a.present]

def build(frames, out):
    labels = ",".join(l for _, l in frames)
    r = subprocess.run([a.vsgrasp, "db", "build", "--object", a.object, "--out", out, "--label", labels]
                       + [pcd(n) for n, _ in frames] + cfg, capture_output=True, text=True)
    if r.returncode: sys.exit(r.stderr)
    return r.stdout.strip().splitlines()[-1]

def detect(frame, db):
    r = subprocess.run([a.vsgrasp, "detect", pcd(frame), "--db", db, "--all-references", "--json"] + cfg,
                       capture_output=True, text=True)
    if r.returncode: sys.exit(r.stderr)
    return json.loads(r.stdout)["frames"][0]

def on_object(det, label):
    o = det["on_label"]
    return o["label"] == label and (o["iou"] >= 0.5 or o["containment"] >= 0.8)

print("%-8s %-6s %5s %5s %6s %6s  %s" % ("frame", "label", "rois", "roi@o", "dets", "on_obj", "result"))
hits = fp_present = 0
surf_ms_per_roi = []
for i, (n, l) in enumerate(present):
    db = os.path.join(tmp, "loo_%s.vsgdb" % n)
    build([p for j, p in enumerate(present) if j != i], db)
    f = detect(n, db)
    if f["rois"]:
        ms = [f["times_ms"]["features"]] + [detect(n, db)["times_ms"]["features"] for _ in range(a.time_runs - 1)]
        surf_ms_per_roi.append(min(ms) / len(f["rois"]))
    L = int(l) // 10 * 10
    roi_on = sum(r["on_label"]["label"] == L and (r["on_label"]["iou"] >= 0.5 or r["on_label"]["containment"] >= 0.8) for r in f["rois"])
    good = sum(on_object(d, L) for d in f["detections"])
    bad = len(f["detections"]) - good
    hits += good > 0; fp_present += bad > 0
    best = max((d["q"] for d in f["detections"] if on_object(d, L)), default=0)
    print("%-8s %-6s %5d %5d %6d %6d  %s" % (n, l, len(f["rois"]), roi_on, len(f["detections"]), good,
          ("hit (q %d)" % best if good else "miss") + (", %d false detection(s)" % bad if bad else "")))
db_all = os.path.join(tmp, "all.vsgdb")
print("database of all %d frames: %s" % (len(present), build(present, db_all)))
fp = 0
for n in a.negatives:
    f = detect(n, db_all)
    fp += bool(f["detections"])
    if f["detections"]:
        print("%-8s %-6s %5d %5s %6d %6s  false positive (q %s)" % (n, "-", len(f["rois"]), "-", len(f["detections"]), "-",
              ",".join(str(int(d["q"])) for d in f["detections"])))
print("present: %d/%d frames hit (leave-one-out), %d with a false detection too" % (hits, len(present), fp_present))
print("absent:  %d/%d frames with a false positive" % (fp, len(a.negatives)))
if surf_ms_per_roi:
    print("SURF per ROI: median %.2f ms, max %.2f ms (%d held-out frames, least of %d runs each)"
          % (statistics.median(surf_ms_per_roi), max(surf_ms_per_roi), len(surf_ms_per_roi), a.time_runs))
