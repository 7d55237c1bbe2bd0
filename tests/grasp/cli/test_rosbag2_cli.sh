#!/usr/bin/env bash
# ROS 2 recordings from the command line: `record --to-mcap` and `--to-rosbag2`
# from a small source, then `info`, `bench read`, `segment`, `db build`,
# `detect` and the viewer on them; the same frame as a PNG pair, a PCD (PCL's
# own, from VSGRASP_DATA), a ROS 1 bag (when built with bags), a ROS 2 MCAP and
# a .db3 gives identical ROIs; rosbag2's own test recordings are listed and
# refused as camera sources by name; bad recordings.
# Usage: test_rosbag2_cli.sh VSGRASP_BINARY [VIEWER_BINARY [DATA_DIR]].
set -u
bin="$1"
viewer="${2:-}"
data="${3:-}"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

topic=/camera/depth_registered/points
check demo 0 "demo" -- "$bin" demo --out "$tmp/demo" --no-sim
frame="$tmp/demo/frame"
check record-to-mcap 0 "recorded 1 frames .* into .*one.mcap \(ROS 2 MCAP, PointCloud2 $topic\)" -- \
  "$bin" record --source "$frame" --frames 5 --to-mcap "$tmp/one.mcap"
check record-to-rosbag2 0 "into .*one_db3/ \(rosbag2 folder, SQLite, PointCloud2 $topic\)" -- \
  "$bin" record --source "$frame" --frames 1 --to-rosbag2 "$tmp/one_db3/"
check rosbag2-folder-files 0 "metadata.yaml" -- ls "$tmp/one_db3"
check rosbag2-metadata 0 "storage_identifier: sqlite3" -- cat "$tmp/one_db3/metadata.yaml"
check record-zstd 0 "into .*z.mcap \(ROS 2 MCAP" -- \
  "$bin" record --source "$tmp/one.mcap" --frames 1 --to-mcap "$tmp/z.mcap" --mcap-compression zstd
check record-no-temporary 1 "" -- bash -c "ls -A '$tmp' | grep -qE '^\.'"
check info-mcap 0 "MCAP file .*one.mcap, PointCloud2 $topic, intrinsics from /camera/depth_registered/camera_info" -- \
  "$bin" info "$tmp/one.mcap"
check info-zstd 0 "MCAP file .*z.mcap, PointCloud2" -- "$bin" info "$tmp/z.mcap"
check info-rosbag2 0 "rosbag2 folder .*one_db3 \(sqlite3, 1 file\), PointCloud2 $topic" -- "$bin" info "$tmp/one_db3"
check info-db3-file 0 "rosbag2 SQLite file .*one_db3_0.db3" -- "$bin" info "$tmp/one_db3/one_db3_0.db3"
check info-mcap-json 0 '"fx": 525' -- "$bin" info "$tmp/one.mcap" --json --topic "$topic"
check bench-read-mcap 0 "read: [0-9.]+ frames/s" -- "$bin" bench read "$tmp/one.mcap" --passes 1
check bench-read-db3 0 "read: [0-9.]+ frames/s" -- "$bin" bench read "$tmp/one_db3" --passes 1
check db-build-mcap 0 "1 references of water_bottle from 1 frames" -- \
  "$bin" db build --object water_bottle --out "$tmp/m.vsgdb" "$tmp/one.mcap" --topic "$topic"
check detect-db3 0 "1 frames, 1 with a detection" -- \
  "$bin" detect "$tmp/one_db3" --db "$tmp/m.vsgdb" --all-references --topic "$topic"

# The same frame through every container: the ROIs (JSON, less timings) and
# the ROI label image are identical.
same_rois() {  # same_rois NAME SOURCE...: segment each, compare with the first
  local name="$1"; shift
  local i=0 first=""
  for s in "$@"; do
    "$bin" segment "$s" --json --out "$tmp/seg_${name}_$i" > "$tmp/seg_${name}_$i.json" 2>&1 || {
      echo "segment $s failed:"; cat "$tmp/seg_${name}_$i.json"; return 1; }
    if [ -z "$first" ]; then first=$i; else
      python3 - "$tmp/seg_${name}_$first.json" "$tmp/seg_${name}_$i.json" <<'EOF' || return 1
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for k in ("rois", "superpixels", "noise", "region_support"):
    if a[k] != b[k]:
        sys.exit(f"{k} differ: {sys.argv[1]} vs {sys.argv[2]}")
print(len(a["rois"]), "ROIs alike")
EOF
      cmp "$tmp/seg_${name}_$first/roi_labels.png" "$tmp/seg_${name}_$i/roi_labels.png" || return 1
    fi
    i=$((i + 1))
  done
  echo "identical ROIs from $# sources"
}
bag_out=() bag_src=()
if "$bin" record --help | grep -q -- "--to-bag" && ! "$bin" info /nonexistent.bag 2>&1 | grep -q "without ROS bag"; then
  bag_out=(--to-bag "$tmp/same.bag") bag_src=("$tmp/same.bag")
fi
check record-same-frame 0 "recorded 1 frames" -- \
  "$bin" record --source "$frame" --frames 1 "${bag_out[@]}" --to-mcap "$tmp/same.mcap" --to-rosbag2 "$tmp/same_db3"
check identical-rois 0 "identical ROIs from" -- \
  same_rois demo "$frame" "${bag_src[@]}" "$tmp/same.mcap" "$tmp/same_db3"
pcd="$data/pcl/milk_cartoon_all_small_clorox.pcd"
if [ -f "$pcd" ]; then
  bag_out=() bag_src=()
  [ "${#bag_src[@]}" -eq 0 ] && [ -f "$tmp/same.bag" ] && bag_out=(--to-bag "$tmp/pcd.bag") bag_src=("$tmp/pcd.bag")
  check record-pcd 0 "recorded 1 frames" -- \
    "$bin" record --source "$pcd" --frames 1 "${bag_out[@]}" --to-mcap "$tmp/pcd.mcap" --to-rosbag2 "$tmp/pcd_db3"
  check identical-rois-pcd 0 "identical ROIs from" -- same_rois pcd "$pcd" "${bag_src[@]}" "$tmp/pcd.mcap" "$tmp/pcd_db3"
else
  echo "note: identical-rois-pcd not run ($pcd absent: scripts/fetch_datasets.sh)"
fi

# The viewer reads ROS 2 recordings too (under a virtual display, where xvfb-run exists).
if [ -n "$viewer" ] && command -v xvfb-run >/dev/null; then
  check viewer-mcap 0 "wrote .*view.png \(640x480\): MCAP file .*one.mcap, PointCloud2 $topic" -- \
    xvfb-run -a "$viewer" "$tmp/one.mcap" --screenshot "$tmp/view.png"
  check viewer-rosbag2 0 "wrote .*view2.png \(640x480\): rosbag2 folder" -- \
    xvfb-run -a "$viewer" "$tmp/one_db3" --screenshot "$tmp/view2.png"
else
  echo "note: viewer-mcap not run (no viewer binary given or no xvfb-run)"
fi

# rosbag2's own recordings hold no camera topic: listed by name and refused.
talker="$data/rosbag2/rosbag2_py/test/resources"
if [ -d "$talker" ]; then
  check rosbag2-talker-mcap 1 "talker: no PointCloud2 topic; .*the recording has .*/topic \(std_msgs/msg/String\)" -- \
    "$bin" info "$talker/mcap/talker"
  check rosbag2-talker-sqlite 1 "talker: no PointCloud2 topic; .*the recording has .*/topic \(std_msgs/msg/String\)" -- \
    "$bin" info "$talker/sqlite3/talker"
  check rosbag2-wrong-topic-type 1 "holds std_msgs/msg/String, expected sensor_msgs/msg/PointCloud2" -- \
    "$bin" info "$talker/mcap/talker" --topic /topic
else
  echo "note: rosbag2 recordings not run ($talker absent: scripts/fetch_datasets.sh)"
fi

# Errors name the file and the topic; a failed record leaves nothing behind.
check no-such-topic 1 "one.mcap: topic /nope: no such topic; the recording has .*$topic" -- \
  "$bin" info "$tmp/one.mcap" --topic /nope
check wrong-type 1 "one.mcap: topic /camera/depth_registered/camera_info: holds sensor_msgs/msg/CameraInfo" -- \
  "$bin" info "$tmp/one.mcap" --topic /camera/depth_registered/camera_info
head -c 100000 "$tmp/one.mcap" > "$tmp/cut.mcap"
check truncated-mcap 1 "cut.mcap" -- "$bin" info "$tmp/cut.mcap"
printf 'not an mcap' > "$tmp/text.mcap"
check not-an-mcap 1 "text.mcap" -- "$bin" info "$tmp/text.mcap"
printf 'not a database at all, no indeed' > "$tmp/text.db3"
check not-a-db3 1 "text.db3" -- "$bin" info "$tmp/text.db3"
check missing-mcap 1 "nowhere.mcap: no such file" -- "$bin" info "$tmp/nowhere.mcap"
check bad-topic-name 1 "bad.mcap: topic '/' is not a usable ROS 2 topic name" -- \
  "$bin" record --source "$frame" --frames 1 --to-mcap "$tmp/bad.mcap" --bag-topic /
check bad-compression 105 "brotli" -- "$bin" record --source "$frame" --to-mcap "$tmp/bad.mcap" --mcap-compression brotli
check rosbag2-exists 1 "one_db3: exists already" -- "$bin" record --source "$frame" --frames 1 --to-rosbag2 "$tmp/one_db3/"
check record-bad-source 1 "cut.mcap" -- "$bin" record --source "$tmp/cut.mcap" --to-mcap "$tmp/never.mcap"
check record-left-nothing 1 "" -- bash -c "ls -A '$tmp' | grep -qE '(never|bad)'"

echo "rosbag2 cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
