#!/usr/bin/env bash
# Runs the vsgrasp tool as a user would and checks exit codes and messages.
# Usage: test_cli.sh VSGRASP_BINARY SHARED_DATA_DIR SOURCE_DIR
set -u
bin="$1"; data="$2"; src="$3"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

check help 0 "info" -- "$bin" --help
check no-subcommand 106 "subcommand" -- "$bin"
check demo 0 "demo: [0-9]+ superpixels, 3 ROIs" -- "$bin" demo --out "$tmp/demo" --no-sim
check grasp-unknown-object 1 "unknown object 'teapot'|teapot" -- "$bin" grasp --object teapot --out "$tmp/grasp_bad"
check grasp-bad-method 105 "method" -- "$bin" grasp --method fast --out "$tmp/grasp_bad"
check grasp-json 0 '^object (not )?touched True$' -- bash -c "\"$bin\" grasp --seed 1 --json --out \"$tmp/grasp\" | python3 -c 'import json,sys; j = json.load(sys.stdin); print(j[\"outcome\"], j[\"success\"])'"
check grasp-run-log 0 '"phase":"approach"' -- grep -m1 approach "$tmp/grasp/run_log.jsonl"
check grasp-run-record 0 '"format_version": 1' -- grep -A1 '"format": "vsgrasp-run"' "$tmp/grasp/run.json"
touch "$tmp/plain_file"
check grasp-out-not-a-folder 1 "plain_file: cannot write a run folder there: it exists and is not a folder" -- \
  "$bin" grasp --out "$tmp/plain_file"
check demo-sim 0 "demo \(sim\): reliable after" -- "$bin" demo --out "$tmp/demo_sim"
check info-demo-pcd 0 '"width": 640' -- "$bin" info "$tmp/demo/frame.pcd" --json
check info-demo-pair 0 "PNG pair" -- "$bin" info "$tmp/demo/frame"
check info-demo-fx 0 '"fx": 52[45]\.' -- "$bin" info "$tmp/demo/frame.pcd" --json
head -c 3000 "$tmp/demo/frame.pcd" > "$tmp/cut.pcd"
check truncated-pcd 1 "cut.pcd" -- "$bin" info "$tmp/cut.pcd"
check missing-path 1 "nowhere" -- "$bin" info "$tmp/nowhere"
printf 'not an image' > "$tmp/demo/frame/depth.png"
check corrupt-depth-png 1 "depth.png" -- "$bin" info "$tmp/demo/frame"

# segment: the figure's six images, rois.json, roi_labels.png; bad input.
check segment 0 "roi 3:" -- "$bin" segment "$tmp/demo/frame.pcd" --out "$tmp/seg"
for f in 1_depth_image 2_detected_contours 3_dilated_contours 4_superpixels 5_filtered_superpixels 6_detected_rois roi_labels; do
  if [ -s "$tmp/seg/$f.png" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL segment wrote no $f.png"; fi
done
check segment-json 0 '"width_m"' -- "$bin" segment "$tmp/demo/frame.pcd" --json
check segment-object 0 "roi 1:" -- "$bin" segment "$tmp/demo/frame.pcd" --object water_bottle
check segment-unknown-object 1 "known objects: .*water_bottle" -- "$bin" segment "$tmp/demo/frame.pcd" --object teapot
check segment-missing 1 "nowhere.pcd" -- "$bin" segment "$tmp/nowhere.pcd"
# --profile: the paper's perception as written (its fixed thresholds), said in the output.
check segment-profile-paper 0 "profile paper .*perception.yaml fields set" -- "$bin" segment "$tmp/demo/frame.pcd" --profile paper
check segment-profile-paper-thresholds 0 "concave 0.220 mm/px\\^2 \\(fixed\\)" -- "$bin" segment "$tmp/demo/frame.pcd" --profile paper
check segment-profile-json 0 '"profile": "vsgrasp"' -- "$bin" segment "$tmp/demo/frame.pcd" --json
check segment-unknown-profile 1 "unknown profile 'nosuch'" -- "$bin" segment "$tmp/demo/frame.pcd" --profile nosuch
sed 's/  roi.part_merge.enabled: false/  roi.part_merge.enable: false/' "$src/configs/profiles/paper.yaml" > "$tmp/typo_profile.yaml"
check segment-profile-typo 1 "typo_profile.yaml:[0-9]+: field 'perception.roi.part_merge.enable': names no field" -- "$bin" segment "$tmp/demo/frame.pcd" --profile "$tmp/typo_profile.yaml"
# scripts/ablation.py: one profile per switch where paper and vsgrasp differ, each loadable, named
# for its base and switch; the paper's perception as a group.
python3 "$src/scripts/ablation.py" --config-dir "$src/configs" --out "$tmp/ablation" >/dev/null
check ablation-profiles 0 "^14$" -- bash -c "ls \"$tmp/ablation/profiles\" | wc -l"
check ablation-paper-with-our-perception 0 "profile paper\+perception .*perception.yaml as it is" -- \
  "$bin" segment "$tmp/demo/frame.pcd" --profile "$tmp/ablation/profiles/paper+perception.yaml"
check ablation-ours-with-the-papers-perception 0 "profile vsgrasp\+perception .*14 perception.yaml fields set" -- \
  "$bin" segment "$tmp/demo/frame.pcd" --profile "$tmp/ablation/profiles/vsgrasp+perception.yaml"
check ablation-ours-with-the-papers-servo 0 "law: paper_proportional" -- cat "$tmp/ablation/profiles/vsgrasp+servo.law.yaml"
mkdir -p "$tmp/badcfg"; cp "$src"/configs/*.yaml "$tmp/badcfg/"; cp -r "$src"/configs/profiles "$tmp/badcfg/"
sed -i 's/k2_px: 6 /k2_px: -1 /' "$tmp/badcfg/perception.yaml"
check segment-bad-config 1 "roi.depth_edges.k2_px" -- "$bin" segment "$tmp/demo/frame.pcd" --config-dir "$tmp/badcfg"
# The nominal kinematics: KDL on the URDF answers as the former MuJoCo path did (IK within 2 mm on every pose).
# The command registry: every command that reads frames has the same frame-source options,
# every command with configs the same --config-dir (grasp/cli/command_registry.h).
for c in info segment detect "db build" record "bench segment" "bench read" "bench db" "features detect"; do
  check "frame-options-$c" 0 "--organise.*|--topic" -- bash -c "\"$bin\" $c --help | grep -E -- '--organise|--topic' | tr '\n' ' '"
  check "frame-options-both-$c" 0 "^2$" -- bash -c "\"$bin\" $c --help | grep -cE -- '^ +(--organise|--topic) '"
done
# --camera-profile, one declaration: on the commands that run the ROI stage on the frames they read, and no other.
for c in info segment detect "db build" "bench segment" "bench db"; do
  check "camera-profile-$c" 0 "^1$" -- bash -c "\"$bin\" $c --help | grep -cE -- '^ +--camera-profile .*noise model the ROI stage'"
done
for c in record "bench read" "features detect"; do
  check "no-camera-profile-$c" 0 "^0$" -- bash -c "\"$bin\" $c --help | grep -cE -- '^ +--camera-profile ' || true"
done
check segment-camera-profile 0 '"camera_profile": "realsense_d4xx"' -- "$bin" segment "$tmp/demo/frame.pcd" --camera-profile realsense_d4xx --json
check info-camera-profile 0 '"camera_profile": "realsense_d4xx"' -- "$bin" info "$tmp/demo/frame.pcd" --camera-profile realsense_d4xx --json
for c in segment info "bench segment"; do
  check "unknown-camera-profile-$c" 1 "unknown camera profile 'nope'; known camera profiles: .*kinect_v1" -- \
    "$bin" $c "$tmp/demo/frame.pcd" --camera-profile nope
done
check features-from-frame 0 "frame.pcd: [0-9]+ keypoints" -- "$bin" features detect "$tmp/demo/frame.pcd" --out "$tmp/ff.yml"
for c in segment detect grasp trials "bench segment" "bench perception" "sim snapshot" "sim arm-error"; do
  check "config-dir-$c" 0 "^1$" -- bash -c "\"$bin\" $c --help | grep -cE -- '^ +--config-dir '"
done
check bench-kinematics 0 '"ik_kdl_reached": 20,' -- "$bin" bench kinematics --poses 20 --json
check bench-segment 0 "speed-up vs peer" -- "$bin" bench segment "$tmp/demo/frame.pcd" --repeats 1
check bench-segment-bad-peer 1 "--peers: unknown peer 'fast'" -- "$bin" bench segment "$tmp/demo/frame.pcd" --peers organised,fast
check bench-segment-none-and-peer 1 "--peers: 'none' cannot" -- "$bin" bench segment "$tmp/demo/frame.pcd" --peers none,lccp
check bench-segment-bad-set 1 "--sets: 'boxes': expected NAME=GLOB" -- "$bin" bench segment "$tmp/demo/frame.pcd" --sets boxes
check bench-segment-empty-set 1 "--sets: set 'b' matches no file" -- "$bin" bench segment "$tmp/demo/frame.pcd" --sets 'a=frame.pcd,b=x*.pcd'
check bench-segment-file-in-no-set 1 "--sets: .*frame.pcd is in no set" -- "$bin" bench segment "$tmp/demo/frame.pcd" --sets 'a=x*.pcd'
check bench-segment-not-mosd 1 "--split-mosd: .*frame.pcd is not an mOSD frame" -- "$bin" bench segment "$tmp/demo/frame.pcd" --split-mosd
# Two sets, both peers: one per_set entry per set with every method, peers by name.
mkdir -p "$tmp/sets"; cp "$tmp/demo/frame.pcd" "$tmp/sets/a.pcd"; cp "$tmp/demo/frame.pcd" "$tmp/sets/b.pcd"
out="$("$bin" bench segment "$tmp/sets" --sets 'one=a.pcd,two=b*.pcd' --peers organised,lccp --repeats 1 --json 2>&1)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert sorted(j["per_set"]) == ["one", "two"], j["per_set"].keys()
for s in j["per_set"].values():
    assert s["frames"] == 1, s
    for m in ("ours", "fixed_thresholds", "organised", "lccp"):
        assert s[m]["median_ms"] > 0, (m, s[m])
        assert s[m]["objects"] == 0 and s[m]["recall"] is None, (m, s[m])  # the demo frame has no labels
assert sorted(j["peers"]) == ["lccp", "organised"], j["peers"].keys()
assert "OrganizedMultiPlaneSegmentation" in j["peers"]["organised"]["name"], j["peers"]
assert "LCCPSegmentation" in j["peers"]["lccp"]["name"], j["peers"]
assert j["peer"]["name"] == j["peers"]["organised"]["name"] and j["speedup_vs_peer"] > 0, j
assert j["peers"]["lccp"]["per_set"]["two"] == j["per_set"]["two"]["lccp"], j["peers"]["lccp"]
assert j["strongest_peer"] is None and all(s["strongest_peer"] is None for s in j["per_set"].values()), j  # no labels
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-segment-sets: $out" | head -20; fi
check bench-segment-sets-text 0 "set two: 1 frames" -- "$bin" bench segment "$tmp/sets" --sets 'one=a.pcd,two=b*.pcd' --repeats 1 --peers none
out="$("$bin" bench segment "$tmp/demo/frame.pcd" --repeats 1 --no-peer --json 2>&1)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["peers"] == {} and "peer" not in j and j["speedup_vs_peer"] is None, j
assert len(j["per_set"]) == 1 and next(iter(j["per_set"].values()))["frames"] == 1, j["per_set"]
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-segment-no-peer: $out" | head -20; fi

# --organise: an unorganised PCD (the demo frame's finite points as a W x 1 list,
# plus a point behind the camera, one outside the image and a farther duplicate).
if python3 - "$tmp/demo/frame.pcd" "$tmp/list.pcd" <<'PY'
import struct, sys, math
def lzf(d, n):
    o = bytearray(); i = 0
    while i < len(d):
        c = d[i]; i += 1
        if c < 32: o += d[i:i + c + 1]; i += c + 1
        else:
            l = c >> 5
            if l == 7: l += d[i]; i += 1
            r = len(o) - ((c & 0x1f) << 8) - d[i] - 1; i += 1
            for k in range(l + 2): o.append(o[r + k])
    assert len(o) == n
    return bytes(o)
b = open(sys.argv[1], 'rb').read(); pos = 0; h = {}
while True:
    e = b.index(b'\n', pos); k, *v = b[pos:e].decode().split(); h[k] = v; pos = e + 1
    if k == 'DATA': break
assert h['DATA'] == ['binary_compressed'] and h['FIELDS'][:3] == ['x', 'y', 'z'], h
n = int(h['WIDTH'][0]) * int(h['HEIGHT'][0]); cs, us = struct.unpack('<II', b[pos:pos + 8])
raw = lzf(b[pos + 8:pos + 8 + cs], us); f = {}
for j, name in enumerate(h['FIELDS']):
    f[name] = struct.unpack('<%d%s' % (n, 'f' if name in 'xyz' else 'I'), raw[4 * n * j:4 * n * (j + 1)])
rgba = f.get('rgba', f.get('rgb'))
pts = [(f['x'][i], f['y'][i], f['z'][i], rgba[i]) for i in range(n) if math.isfinite(f['z'][i])]
x, y, z, c = pts[len(pts) // 2]
pts += [(0.0, 0.0, -1.0, 0), (5.0, 0.0, 1.0, 0), (2 * x, 2 * y, 2 * z, 0)]
with open(sys.argv[2], 'w') as o:
    o.write('VERSION .7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH %d\nHEIGHT 1\n'
            'VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n' % (len(pts), len(pts)))
    o.write(''.join('%.9g %.9g %.9g %d\n' % p for p in pts))
print(len(pts) - 3, file=open(sys.argv[2] + '.n', 'w'))
PY
then
  n="$(cat "$tmp/list.pcd.n")"
  check info-unorganised 0 "unorganised.*--organise kinect" -- "$bin" info "$tmp/list.pcd"
  check segment-unorganised 1 "list.pcd.*unorganised.*--organise kinect" -- "$bin" segment "$tmp/list.pcd"
  check info-organise 0 "\"pixels_filled\": $n,|\"dropped\": 2,|\"collisions\": 1," -- "$bin" info "$tmp/list.pcd" --organise kinect --json
  out="$("$bin" info "$tmp/list.pcd" --organise 525,525,319.5,239.5,640,480 --json 2>&1)"
  if python3 - "$out" "$n" <<'PY'
import json, sys
j = json.loads(sys.argv[1]); o = j["organise"]
assert j["organized"] is True and j["width"] == 640 and j["height"] == 480 and j["fx"] == 525, j
assert o["pixels_filled"] == int(sys.argv[2]) and o["collisions"] == 1, o
assert o["dropped_invalid"] == 1 and o["dropped_outside"] == 1 and o["dropped"] == 2, o
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL info-organise-json: $out"; fi
  "$bin" segment "$tmp/demo/frame.pcd" --json > "$tmp/seg_grid.json" 2>/dev/null
  "$bin" segment "$tmp/list.pcd" --organise kinect --json > "$tmp/seg_list.json" 2>"$tmp/seg_list.err"
  if python3 - "$tmp/seg_grid.json" "$tmp/seg_list.json" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
box = lambda j: sorted(tuple(r["bbox"]) + (r["pixels"],) for r in j["rois"])
assert len(a["rois"]) == 3 and box(a) == box(b), (box(a), box(b))
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL segment-organise: ROIs differ from the organised frame's"; fi
  grep -q "list.pcd: organised .* 2 dropped" "$tmp/seg_list.err" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL segment-organise: no dropped count on stderr"; cat "$tmp/seg_list.err"; }
  check organise-bad-count 1 "--organise '525,525,319.5': 3 values" -- "$bin" segment "$tmp/list.pcd" --organise 525,525,319.5
  check organise-bad-number 1 "--organise '525,five.*fy 'five' is not a number" -- "$bin" info "$tmp/list.pcd" --organise 525,five,319.5,239.5,640,480
  check organise-bad-focal 1 "--organise.*positive" -- "$bin" bench segment "$tmp/list.pcd" --organise 0,525,319.5,239.5,640,480
  check organise-bad-size 1 "--organise.*W must be an integer" -- "$bin" db build --object water_bottle --out "$tmp/x.vsgdb" "$tmp/list.pcd" --organise 525,525,319.5,239.5,-640,480
  check bench-segment-organise 0 "ROI pipeline on 1 frames" -- "$bin" bench segment "$tmp/list.pcd" --organise kinect --repeats 1 --no-peer
  check db-build-organise 0 "1 references of water_bottle" -- "$bin" db build --object water_bottle --out "$tmp/list.vsgdb" "$tmp/list.pcd" --organise kinect
else
  fail=$((fail + 1)); echo "FAIL organise: could not write the unorganised PCD"
fi

# features detect: FileStorage output with keypoints and descriptors; bad input.
check features-json 0 '"keypoints": ?[0-9]+' -- "$bin" features detect "$tmp/seg/6_detected_rois.png" --out "$tmp/f.yml" --json
if grep -q "^keypoints:" "$tmp/f.yml" && grep -q "^descriptors:" "$tmp/f.yml"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL features yml lacks nodes"; fi
check features-orb 0 "orb" -- "$bin" features detect "$tmp/seg/6_detected_rois.png" --detector orb --out "$tmp/o.yml"
check features-unknown-detector 1 "known: surf" -- "$bin" features detect "$tmp/seg/6_detected_rois.png" --detector brisk --out "$tmp/b.yml"
check features-16bit 1 "8 bits" -- "$bin" features detect "$tmp/seg/roi_labels.png" --out "$tmp/x.yml"
check features-bad-mask 1 "mask must be" -- "$bin" features detect "$tmp/seg/6_detected_rois.png" --mask "$tmp/seg/roi_labels.png" --out "$tmp/x.yml"
check features-no-out 106 "--out is required" -- "$bin" features detect "$tmp/seg/6_detected_rois.png"
if [ -d "$data/oxford/graf" ]; then
  out="$("$bin" bench features "$data/oxford/graf" --detectors surf sift --runs 1 --json | sed -n '/^{/,$p')"
  if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
surf = j["sequences"]["graf"]["surf"]["pairs"]
assert len(surf) == 5 and surf[0]["repeatability"] > 0.3, surf[0]
assert surf[0]["repeatability"] > surf[4]["repeatability"], "repeatability should fall with viewpoint change"
assert j["vga"]["surf"]["ms_sixteenth_area"] < j["vga"]["surf"]["ms"], j["vga"]
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL oxford-bench: $out" | head -5; fi
else
  echo "skip: $data/oxford not found (shared data absent)"
fi

# sim snapshot / record
check sim-snapshot 0 "wrote" -- "$bin" sim snapshot --seed 3 --object soda_can --out "$tmp/snap"
check sim-snapshot-pair 0 '"valid_fraction": 0\.[6-9]' -- "$bin" info "$tmp/snap" --json
check sim-snapshot-unknown 1 "known objects" -- "$bin" sim snapshot --object teapot --out "$tmp/snap2"
# D4xx-like active stereo on the wood-grain table with three objects.
check sim-snapshot-d4xx 0 "water_bottle at .*soda_can at .*coffee_can at .*active_stereo depth model" -- \
  "$bin" sim snapshot --scene "$src/configs/sim/d4xx_table_scene.xml" --sensor d4xx \
  --object water_bottle,soda_can,coffee_can --out "$tmp/snap_d4xx"
check sim-snapshot-d4xx-pair 0 '"valid_fraction": 0\.[6-9]' -- "$bin" info "$tmp/snap_d4xx" --json
check sim-snapshot-d4xx-pcd 0 '"width": 640' -- "$bin" info "$tmp/snap_d4xx/frame.pcd" --json
# The ROI stage on that D4xx frame with the D4xx profile: the frame's own noise is measured (higher than
# the Xtion's) and the three objects (bottle, soda can, coffee can) come out as ROIs of their sizes.
segd4="$("$bin" segment "$tmp/snap_d4xx/frame.pcd" --camera-profile realsense_d4xx --json 2>&1)"
if python3 - "$segd4" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["noise"]["estimated"] and j["noise"]["camera_profile"] == "realsense_d4xx", j["noise"]
assert j["noise"]["sigma_z_mm_at_1m"] > 2.5, j["noise"]
sizes = {"water_bottle": (0.070, 0.230), "soda_can": (0.066, 0.122), "coffee_can": (0.100, 0.150)}
rois = [(r["width_m"], r["height_m"]) for r in j["rois"]]
for name, (d, h) in sizes.items():
    assert any(abs(w - d) < 0.2 * d and 0.8 * h <= hh <= 1.1 * h for w, hh in rois), (name, rois)
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL segment-d4xx-three-objects: $segd4" | head -40; fi
# The ground truth beside the frame, and ROIs scored against it (scripts/sim_rois.py): on seed 14 the
# soda can stands 3.5 cm in front of the coffee can, whose top shows over it (a step smaller than a
# depth jump: part merging joined them before); on seed 12 the bottle hides the soda can entirely.
check sim-snapshot-d4xx-truth 0 "name: coffee_can" -- cat "$tmp/snap_d4xx/objects.yaml"
check sim-rois-step 0 "seed 14: 3 ROIs, other 0, floor 0; water_bottle found .*, soda_can found .*, coffee_can found" -- \
  python3 "$src/scripts/sim_rois.py" --seeds 14 --bin "$bin" --out "$tmp/simrois"
check sim-rois-hidden 0 "soda_can +0 / 1 +0 / 1 " -- \
  python3 "$src/scripts/sim_rois.py" --seeds 12 --bin "$bin" --out "$tmp/simrois"
check sim-rois-no-binary 1 "sim_rois: cannot run $tmp/nowhere/vsgrasp" -- \
  python3 "$src/scripts/sim_rois.py" --seeds 1 --bin "$tmp/nowhere/vsgrasp" --out "$tmp/simrois_nobin"
printf 'objects:\n  - name: soda_can\n    base_m: [0.1, 0.2]\n' > "$tmp/bad_objects.yaml"
check sim-rois-bad-truth 1 "bad_objects.yaml:3: 'base_m' is not a number or a 3-vector" -- \
  python3 -c "import sys; sys.path.insert(0, '$src/scripts'); import sim_rois; sim_rois.read_objects('$tmp/bad_objects.yaml')"
check segment-unknown-profile 1 "unknown camera profile 'kinect_v9'.*realsense_d4xx" -- \
  "$bin" segment "$tmp/snap_d4xx/frame.pcd" --camera-profile kinect_v9
check info-noise-report 0 "depth noise: sigma_d2 .* mm/px\^2 at 1 m" -- "$bin" info "$tmp/snap_d4xx/frame.pcd"
check segment-noise-report 0 "depth noise: sigma_d2 .* mm/px\^2 at 1 m" -- "$bin" segment "$tmp/snap_d4xx/frame.pcd"
check sim-snapshot-bad-sensor 1 "unknown depth sensor model 'lidar'" -- "$bin" sim snapshot --sensor lidar --out "$tmp/snap3"
check sim-snapshot-no-scene 1 "nowhere.xml: no such scene file" -- "$bin" sim snapshot --scene "$tmp/nowhere.xml" --out "$tmp/snap3"
mkdir -p "$tmp/badcfg3"; cp -r "$src"/configs/. "$tmp/badcfg3/"
sed -i 's/^    window_px: 7 /    window_px: 8 /' "$tmp/badcfg3/sim.yaml"
check sim-bad-stereo-window 1 "sim.yaml.*sensor.active_stereo.window_px.*odd" -- "$bin" sim snapshot --config-dir "$tmp/badcfg3" --out "$tmp/snap3"
check bench-sim-d4xx 0 "active_stereo depth model on.*x real time" -- "$bin" bench sim --seconds 0.5 --sensor active_stereo
check bench-sim 0 "x real time" -- "$bin" bench sim --seconds 0.5
out="$("$bin" bench perception --placements 1 --frames 3 --json 2>&1)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1][sys.argv[1].index("{"):])
assert j["frames"] == 3 and j["threads"] == 1, j
st = j["stages"]
for k in ("organised cloud", "object detection (ROIs + SURF + database)", "gripper tracking (E1/E2 + flood fill + Kalman)", "total"):
    assert 0 < st[k]["median_ms"] <= st[k]["max_ms"], (k, st[k])
assert abs(j["median_over_target"] - j["median_ms"] / j["target_ms"]) < 1e-9, j
assert j["frames_with_gripper"] >= 1, j
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-perception: $out" | head -5; fi
# bench soak: the fields of a short soak (its targets are the benchmark's to judge, not a test's); bad counts named.
out="$("$bin" bench soak --frames 300 --pool 20 --placements 2 --sample-every 100 --json 2>&1)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1][sys.argv[1].index("{"):])
assert j["frames"] == 300 and j["pool_frames"] == 20 and j["placements"] == 2 and j["threads"] == 1, j
assert j["tasks"] == 1 and j["baseline_frame"] == 150 and j["frames_per_s"] > 0, j
for k in ("start", "baseline", "end"):
    assert j["rss_mib"][k] > 0 and j["heap_in_use_mib"][k] > 0, (k, j["rss_mib"], j["heap_in_use_mib"])
assert abs(j["rss_growth_mib"] - (j["rss_mib"]["end"] - j["rss_mib"]["baseline"])) < 1e-9, j
assert abs(j["rss_growth_pct"] - 100 * j["rss_growth_mib"] / j["rss_mib"]["baseline"]) < 1e-9, j
assert [s["frame"] for s in j["memory_samples"]] == [0, 100, 150, 200, 300], j["memory_samples"]
for k in ("frame_ms", "cpu_ms"):
    assert 0 < j[k]["p50"] <= j[k]["p99"] <= j[k]["max"], (k, j[k])
assert 0 <= j["off_cpu_ms"]["p50"] <= j["off_cpu_ms"]["p99"] <= j["off_cpu_ms"]["max"], j["off_cpu_ms"]
assert abs(j["p99_over_p50"] - j["frame_ms"]["p99"] / j["frame_ms"]["p50"]) < 1e-9, j
assert 0 < j["approach_frames"] < 300 and j["approach_frames_with_gripper"] >= 1, j
assert j["frames_with_detections"] >= 1, j
assert j["pass"] == (j["meets_rss_target"] and j["meets_p99_target"]), j
assert j["targets"] == {"rss_growth_pct_max": 2.0, "p99_over_p50_max": 2.0}, j["targets"]
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-soak: $out" | head -20; fi
check bench-soak-text 0 "RSS: start .* MiB, after 10 frames .* MiB, end .*p99 / p50: .* <= 2.0: (PASS|FAIL)" -- \
  bash -c "\"$bin\" bench soak --frames 20 --pool 4 --placements 1 2>/dev/null | tr '\n' ' '"
check bench-soak-no-frames 1 "--frames: must be at least 1 \(got 0\)" -- "$bin" bench soak --frames 0
check bench-soak-no-pool 1 "--pool: must be at least 1 \(got 0\)" -- "$bin" bench soak --pool 0
check record-sim 0 "recorded 3 frames" -- "$bin" record --source sim --frames 3 --out "$tmp/rec"
check record-tum 0 '"frames": 3' -- "$bin" info "$tmp/rec" --json
check record-openni2 1 "no OpenNI2 device" -- "$bin" record --source openni2 --frames 1 --out "$tmp/oni"
if [ -e "$tmp/oni" ]; then fail=$((fail + 1)); echo "FAIL record-openni2 left a folder"; else pass=$((pass + 1)); fi
check record-dataset 0 "recorded 1 frames" -- "$bin" record --source "$tmp/snap" --frames 5 --out "$tmp/rec2"

out="$("$bin" sim arm-error --moves 40 --json)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["moves"] >= 35 and 18 <= j["mean_mm"] <= 50 and j["p50_mm"] <= j["p90_mm"] <= j["max_mm"], j
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL sim-arm-error: $out"; fi

# db build / info / bench db
check db-build 0 "1 references of water_bottle" -- "$bin" db build --object water_bottle --out "$tmp/bottle.vsgdb" "$tmp/demo/frame.pcd"
check db-info 0 '"references": 1' -- "$bin" db info "$tmp/bottle.vsgdb" --json
check db-unknown-object 1 "known objects" -- "$bin" db build --object teapot --out "$tmp/t.vsgdb" "$tmp/demo/frame.pcd"
head -c 100 "$tmp/bottle.vsgdb" > "$tmp/cut.vsgdb"
check db-truncated 1 "cut.vsgdb" -- "$bin" db info "$tmp/cut.vsgdb"
mkdir -p "$tmp/pencfg"; cp "$src"/configs/*.yaml "$tmp/pencfg/"; cp -r "$src"/configs/profiles "$tmp/pencfg/"
printf '  - name: barrel\n    diameter_m: 0.400\n    height_m: 0.900\n    mass_kg: 9.0\n    colour: grey\n' >> "$tmp/pencfg/objects.yaml"
check db-no-roi 1 "no frame gave a reference" -- "$bin" db build --object barrel --out "$tmp/d.vsgdb" "$tmp/demo/frame.pcd" --config-dir "$tmp/pencfg"
if [ -e "$tmp/d.vsgdb" ]; then fail=$((fail + 1)); echo "FAIL db-no-roi left a file"; else pass=$((pass + 1)); fi
out="$("$bin" bench db --sizes 10 20 --frames 2 --out "$tmp/bdb" --json)"
if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["sizes"] == [10, 20] and len(j["all_ms"]) == 2 and len(j["probabilistic_ms"]) == 2, j
# Times are the benchmark's to report, not a test's to compare (a loaded machine reorders them):
# only that each was measured.
assert all(t > 0 for t in j["all_ms"] + j["probabilistic_ms"]), "every size was timed"
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-db: $out"; fi
if [ -s "$tmp/bdb/matching_time.csv" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL bench-db wrote no csv"; fi

if [ -d "$data/mosd" ]; then
  check db-build-label 0 "1 references of mug" -- "$bin" db build --object mug --label 60 --out "$tmp/mug.vsgdb" "$data/mosd/learn33.pcd"
fi

# detect: a database from one simulated snapshot (the camera pose travels in its
# PCD), detection on a recording of the same placement (TUM: no pose, camera
# frame) and on the snapshot itself (base frame: h near the placed object).
"$bin" sim snapshot --seed 4 --object water_bottle --out "$tmp/snapwb" > "$tmp/snapwb.txt"
"$bin" record --source sim --seed 4 --frames 4 --out "$tmp/recwb" > /dev/null
check detect-db-build 0 "1 references of water_bottle" -- "$bin" db build --object water_bottle --out "$tmp/wb.vsgdb" "$tmp/snapwb/frame.pcd"
out="$("$bin" detect "$tmp/recwb" --db "$tmp/wb.vsgdb" --all-references --out "$tmp/det" --json 2>&1)"
if python3 - "$out" "$tmp/det/detections.json" <<'PY'
import json, sys
j = json.loads(sys.argv[1]); f = json.load(open(sys.argv[2]))
assert j == f, "detections.json differs from --json"
assert j["object"] == "water_bottle" and j["positions_in"].startswith("camera frame"), j["positions_in"]
fr = j["frames"]
assert len(fr) == 4 and all(b["stamp"] > a["stamp"] for a, b in zip(fr, fr[1:])), [x["stamp"] for x in fr]
hit = [x for x in fr if x["detections"]]
assert len(hit) >= 3, [len(x["detections"]) for x in fr]
for x in hit:
    d = x["detections"][0]
    assert set(d) >= {"h", "q", "t", "a", "bbox", "roi"} and d["q"] >= 8 and d["t"] == x["stamp"], d
    assert 0.5 < d["h"][2] < 1.5, d  # in front of the camera
    assert x["rois"][d["roi"] - 1]["bbox"] == d["bbox"], x
e = j["estimate"]  # the filter drops j = 2 outliers of its entries
assert e and e["entries"] == sum(len(x["detections"]) for x in fr) - 2 and e["Q"] < 0.02, e
assert sum((p - q) ** 2 for p, q in zip(e["E"], hit[-1]["detections"][0]["h"])) ** 0.5 < 0.01, e
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL detect-sim-sequence: $out" | head -20; fi
out="$("$bin" detect "$tmp/snapwb/frame.pcd" --db "$tmp/wb.vsgdb" --json 2>&1)"
if python3 - "$out" "$(cat "$tmp/snapwb.txt")" <<'PY'
import json, re, sys
j = json.loads(sys.argv[1])
x, y = map(float, re.search(r"at \(([-\d.]+), ([-\d.]+)\) m", sys.argv[2]).groups())
assert j["positions_in"] == "robot base frame", j["positions_in"]
d = j["frames"][0]["detections"]
assert d, "no detection on the reference frame itself"
assert ((d[0]["h"][0] - x) ** 2 + (d[0]["h"][1] - y) ** 2) ** 0.5 < 0.02, (d[0]["h"], x, y)
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL detect-sim-base-frame: $out" | head -20; fi
check detect-text 0 "positions in the camera frame \(the frames have no camera pose\)" -- "$bin" detect "$tmp/recwb" --db "$tmp/wb.vsgdb"
check detect-profile 0 "profile paper .*perception.yaml fields set" -- "$bin" detect "$tmp/recwb" --db "$tmp/wb.vsgdb" --profile paper
check detect-missing-db 1 "nowhere.vsgdb" -- "$bin" detect "$tmp/recwb" --db "$tmp/nowhere.vsgdb" --out "$tmp/det_bad"
check detect-corrupt-db 1 "cut.vsgdb" -- "$bin" detect "$tmp/recwb" --db "$tmp/cut.vsgdb"
check detect-unknown-object 1 "unknown object 'teapot'" -- "$bin" detect "$tmp/recwb" --db "$tmp/wb.vsgdb" --object teapot
check detect-other-object 1 "wb.vsgdb: the database holds no reference of --object 'mug' \\(it holds 'water_bottle'\\)" -- "$bin" detect "$tmp/recwb" --db "$tmp/wb.vsgdb" --object mug
mkdir -p "$tmp/emptyseq"
check detect-empty-sequence 1 "emptyseq" -- "$bin" detect "$tmp/emptyseq" --db "$tmp/wb.vsgdb"
check detect-missing-frames 1 "nowhere" -- "$bin" detect "$tmp/nowhere" --db "$tmp/wb.vsgdb"
if [ -e "$tmp/det_bad" ]; then fail=$((fail + 1)); echo "FAIL detect left output"; else pass=$((pass + 1)); fi

if [ -d "$data/mosd" ]; then
  # The printed white mug of mOSD: label 50 in learn33, 30 in learn38 (one label per frame).
  check db-build-labels 0 "2 references of mug from 2 frames" -- "$bin" db build --object mug --label 50,30 --out "$tmp/pmug.vsgdb" "$data/mosd/learn33.pcd" "$data/mosd/learn38.pcd"
  check db-build-label-count 1 "--label takes one label for all FRAMES or one per FRAMES path \(3 labels, 2 paths\)" -- "$bin" db build --object mug --label 50,30,40 --out "$tmp/x.vsgdb" "$data/mosd/learn33.pcd" "$data/mosd/learn38.pcd"
  out="$("$bin" detect "$data/mosd/learn33.pcd" "$data/mosd/learn40.pcd" --db "$tmp/pmug.vsgdb" --all-references --json 2>&1)"
  if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
a, b = j["frames"]
assert j["positions_in"].startswith("camera frame"), j
# learn33 holds the mug (a reference frame): found, on its labelled points.
assert a["detections"] and a["detections"][0]["on_label"]["label"] == 50 and a["detections"][0]["on_label"]["iou"] > 0.5, a["detections"]
# learn40 holds a white tin of the same size with flowers, not the mug.
assert any(r["on_label"]["label"] == 30 for r in b["rois"]) and not b["detections"], b
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL detect-mosd: $out" | head -20; fi
fi

if [ -d "$data/mosd" ]; then
  # The learn frames in mOSD_README's four categories, with all three PCL peers: the issue's targets (recall >= 0.90
  # and precision >= 0.80 over all, stacked boxes recall >= 0.85, per category no lower than the strongest peer's recall).
  # Under the sanitizers (60 s there, 13 s in Release) the figures are the normal build's to check: the
  # four-frame run after it puts every method through the sanitizers.
  if [ "${VSGRASP_SANITIZED:-0}" = 1 ]; then
    echo "skip mosd-bench: the 45-frame figures are checked in the normal build"
  else
  out="$("$bin" bench segment "$data/mosd" --split-mosd --repeats 1 --json)"
  if python3 - "$out" "$(ls "$data"/mosd/*.pcd | wc -l)" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["frames"] == int(sys.argv[2]), j
frames = {k: v["frames"] for k, v in j["per_set"].items()}
assert frames == {"boxes": 17, "stacked_boxes": 8, "occluded_objects": 8, "cylindric_objects": 12}, frames
cyl = j["per_set"]["cylindric_objects"]["ours"]
assert cyl["objects"] >= 30, cyl
assert j["recall"] >= 0.90 and j["precision"] >= 0.80, (j["recall"], j["precision"])
assert j["per_set"]["stacked_boxes"]["ours"]["recall"] >= 0.85, j["per_set"]["stacked_boxes"]
for name, s in j["per_set"].items():
    assert s["strongest_peer"]["ours_minus_peer_recall"] >= 0, (name, s["ours"], s["strongest_peer"])
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL mosd-bench: $out"; fi
  fi
  # One frame of each mOSD category, all four methods: per-set figures add up to the overall ones.
  out="$("$bin" bench segment "$data"/mosd/learn{3,20,28,40}.pcd --split-mosd --repeats 1 --json)"
  if python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
sets = ["boxes", "stacked_boxes", "occluded_objects", "cylindric_objects"]
assert sorted(j["per_set"]) == sorted(sets), j["per_set"].keys()
assert all(j["per_set"][s]["frames"] == 1 for s in sets), j["per_set"]
def total(m, k):
    return sum(j["per_set"][s][m][k] for s in sets)
for m in ("ours", "fixed_thresholds", "organised", "lccp", "lccp_ec_sc"):
    assert all(j["per_set"][s][m]["objects"] >= 1 for s in sets), m
    overall = j if m == "ours" else j["fixed_thresholds"] if m == "fixed_thresholds" else j["peers"][m]
    assert abs(overall["recall"] - total(m, "found") / total(m, "objects")) < 1e-9, m
    assert abs(overall["precision"] - total(m, "correct") / total(m, "rois")) < 1e-9, m
for k, o in (("found", "found"), ("objects", "in_size_range"), ("rois", "rois"), ("correct", "correct_rois")):
    assert total("ours", k) == j["objects"][o], k
assert 0 <= j["peers"]["lccp"]["recall"] <= 1 and 0 <= j["peers"]["lccp"]["precision"] <= 1, j["peers"]["lccp"]
for p in ("organised", "lccp", "lccp_ec_sc"):
    assert j["peers"][p]["per_set"] == {s: j["per_set"][s][p] for s in sets}, p
    # Every segment before the size filter, scored the same way: the filter only removes segments.
    seg = j["peers"][p]["segments"]
    assert seg["objects"] == j["peers"][p]["objects"] and seg["found"] >= j["peers"][p]["found"], (p, seg)
    assert seg["segments"] >= j["peers"][p]["rois"] and seg["correct"] >= j["peers"][p]["correct"], (p, seg)
    assert seg["found"] == sum(j["per_set"][s][p]["segments"]["found"] for s in sets), p
# The strongest peer: the highest recall after the size filter, per set and overall.
for s in sets + [None]:
    got = j["per_set"][s]["strongest_peer"] if s else j["strongest_peer"]
    ours = j["per_set"][s]["ours"]["recall"] if s else j["recall"]
    recalls = {p: (j["per_set"][s][p] if s else j["peers"][p])["recall"] for p in ("organised", "lccp", "lccp_ec_sc")}
    assert got["recall"] == max(recalls.values()) and recalls[got["id"]] == got["recall"], (s, got, recalls)
    assert abs(got["ours_minus_peer_recall"] - (ours - got["recall"])) < 1e-9, (s, got)
PY
  then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL mosd-bench-split: $out" | head -30; fi
else
  echo "skip: $data/mosd not found (shared data absent)"
fi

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

# Worlds and distractors: bad values are named; a grasp in the paper world among two
# distractors records both in its run folder.
check trials-unknown-world 1 "unknown world 'moon'.*harsh, paper" -- "$bin" trials --trials 2 --world moon --out "$tmp/bad"
check grasp-unknown-world 1 "unknown world 'moon'" -- "$bin" grasp --world moon --out "$tmp/bad"
check trials-bad-distractors 1 "--distractors 5: must be in 0..4" -- "$bin" trials --trials 2 --distractors 5 --out "$tmp/bad"
check grasp-bad-distractors 1 "--distractors -1" -- "$bin" grasp --distractors -1 --out "$tmp/bad"
"$bin" grasp --world paper --distractors 2 --seed 4 --quiet --no-clouds --out "$tmp/gd" >/dev/null 2>&1; rc=$?
if [ "$rc" -le 4 ] && [ "$rc" -ne 1 ] && python3 - "$tmp/gd" <<'PY'
import json, sys, os
m = json.load(open(os.path.join(sys.argv[1], "run.json")))
r = json.load(open(os.path.join(sys.argv[1], "result.json")))
assert m["world"] == "paper" and r["world"] == "paper", (m.get("world"), r.get("world"))
assert len(m["distractors"]) == 2 and "water_bottle" not in m["distractors"], m["distractors"]
PY
then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL grasp-paper-distractors (exit $rc)"; fi
check trials-unknown-profile 1 "unknown profile 'nosuch'" -- "$bin" trials --trials 2 --profile nosuch --out "$tmp/bad"
check grasp-unknown-profile 1 "unknown profile 'nosuch' \\(known: paper, vsgrasp" -- "$bin" grasp --profile nosuch --out "$tmp/bad"
check grasp-missing-profile-file 1 "nowhere.yaml': not found" -- "$bin" grasp --profile "$tmp/nowhere.yaml" --out "$tmp/bad"
sed 's/law: paper_proportional/law: sometimes/' "$src/configs/profiles/paper.yaml" > "$tmp/bad_profile.yaml"
check grasp-bad-profile-field 1 "bad_profile.yaml" -- "$bin" grasp --profile "$tmp/bad_profile.yaml" --out "$tmp/bad"
check grasp-bad-profile-field-name 1 "servo.law': unknown servo law 'sometimes' \\(known: stop_and_look, while_moving, paper_proportional\\)" -- "$bin" grasp --profile "$tmp/bad_profile.yaml" --out "$tmp/bad"

# New config fields: out-of-range values name the file and field.
mkdir -p "$tmp/badcfg2"; cp -r "$src"/configs/. "$tmp/badcfg2/"
sed -i 's/^  elbow_away: \[0.0, -1.0, 0.0\]/  elbow_away: [0.0, 0.0, 0.0]/' "$tmp/badcfg2/sim.yaml"
check grasp-bad-elbow 1 "sim.yaml.*arm.elbow_away" -- "$bin" grasp --config-dir "$tmp/badcfg2" --out "$tmp/bad"
cp "$src/configs/sim.yaml" "$tmp/badcfg2/sim.yaml"
sed -i 's/^  max_search_margin_m: 0.08 /  max_search_margin_m: 0.0 /' "$tmp/badcfg2/perception.yaml"
check grasp-bad-search-margin 1 "perception.yaml.*gripper.max_search_margin_m" -- "$bin" grasp --config-dir "$tmp/badcfg2" --out "$tmp/bad"
cp "$src/configs/perception.yaml" "$tmp/badcfg2/perception.yaml"
sed -i 's/^  stop_spacing_m: 0.04 /  stop_spacing_m: 0.0 /' "$tmp/badcfg2/grasp.yaml"
check grasp-bad-stop-spacing 1 "grasp.yaml.*approach.stop_spacing_m" -- "$bin" grasp --config-dir "$tmp/badcfg2" --out "$tmp/bad"

# README's second command must be what CI runs.
readme_test="$(grep -m1 -A0 -E '^(\./)?scripts/test\.sh' "$src/README.md" || true)"
if [ -n "$readme_test" ] && grep -qF "$readme_test" "$src/.ci/run"; then pass=$((pass + 1));
else fail=$((fail + 1)); echo "FAIL readme-ci: README test command '$readme_test' not found in .ci/run"; fi

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
