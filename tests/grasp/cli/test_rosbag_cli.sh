#!/usr/bin/env bash
# ROS bags from the command line: `record --to-bag` from a small source, then
# `info`, `bench read`, `bench segment`, `segment`, `db build`, `detect` and
# `features detect` on that bag, and bad bags.
# Usage: test_rosbag_cli.sh VSGRASP_BINARY [VIEWER_BINARY]. Exit 77 (skipped) when vsgrasp
# was built without ROS bag support.
set -u
bin="$1"
viewer="${2:-}"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

touch "$tmp/probe.bag"
if "$bin" info "$tmp/probe.bag" 2>&1 | grep -q "built without ROS bag support"; then
  echo "skipped: this vsgrasp was built without ROS bag support (VSGRASP_WITH_ROSBAG=OFF)"
  exit 77
fi

check demo 0 "demo" -- "$bin" demo --out "$tmp/demo" --no-sim
check record-to-bag 0 "recorded 1 frames .* into .*one.bag \(ROS bag, PointCloud2 /camera/depth_registered/points\)" -- \
  "$bin" record --source "$tmp/demo/frame" --frames 5 --to-bag "$tmp/one.bag"
check record-no-temporary 1 "" -- bash -c "ls -A '$tmp' | grep -q '^\.tmp-'"
check bad-bag-topic 1 "bad.bag: topic '/' is not a usable point cloud topic name" -- \
  "$bin" record --source "$tmp/demo/frame" --frames 1 --to-bag "$tmp/bad.bag" --bag-topic /
check bad-bag-topic-nothing-written 1 "" -- bash -c "ls -A '$tmp' | grep -q 'bad\.bag'"
check info-bag 0 "ROS bag .*one.bag, PointCloud2 /camera/depth_registered/points, intrinsics from /camera/depth_registered/camera_info" -- \
  "$bin" info "$tmp/one.bag"
check info-bag-json 0 '"width": 640' -- "$bin" info "$tmp/one.bag" --json
check info-bag-fx 0 '"fx": 525' -- "$bin" info "$tmp/one.bag" --json --topic /camera/depth_registered/points
# Both outputs at once, a configured topic and frame id; the bag as a source again.
check record-both 0 "into .*tum \(TUM RGB-D layout\) and .*two.bag \(ROS bag, PointCloud2 /cam/points\)" -- \
  "$bin" record --source "$tmp/one.bag" --frames 1 --out "$tmp/tum" --to-bag "$tmp/two.bag" --bag-topic /cam/points \
  --frame-id cam_optical
check tum-written 0 "rgb/" -- cat "$tmp/tum/rgb.txt"
check info-two 0 "PointCloud2 /cam/points" -- "$bin" info "$tmp/two.bag" --topic /cam/points
check bench-read 0 "read: [0-9.]+ frames/s" -- "$bin" bench read "$tmp/one.bag" --passes 1
check bench-segment-bag 0 "ROI pipeline on 1 frames" -- "$bin" bench segment "$tmp/one.bag" --repeats 1 --no-peer
# segment, db build and detect read the stream --topic names (one.bag holds only that one, two.bag another);
# a topic the bag lacks, or an unknown --camera-profile, is an error naming it.
topic=/camera/depth_registered/points
check segment-bag 0 "one.bag: [0-9]+ superpixels, 3 ROIs" -- "$bin" segment "$tmp/one.bag" --topic "$topic"
check segment-bag-profile 0 '"camera_profile": "realsense_d4xx"' -- \
  "$bin" segment "$tmp/one.bag" --topic "$topic" --camera-profile realsense_d4xx --json
check segment-bag-other-topic 1 "two.bag: topic $topic: no such topic; the bag has .*/cam/points" -- \
  "$bin" segment "$tmp/two.bag" --topic "$topic"
check db-build-bag 0 "1 references of water_bottle from 1 frames" -- \
  "$bin" db build --object water_bottle --out "$tmp/bag.vsgdb" "$tmp/one.bag" --topic "$topic"
check db-build-bag-two 0 "1 references of water_bottle from 1 frames" -- \
  "$bin" db build --object water_bottle --out "$tmp/bag2.vsgdb" "$tmp/two.bag" --topic /cam/points
check db-build-bag-wrong-topic 1 "one.bag: topic /nope: no such topic" -- \
  "$bin" db build --object water_bottle --out "$tmp/x.vsgdb" "$tmp/one.bag" --topic /nope
check detect-bag 0 "1 frames, 1 with a detection" -- \
  "$bin" detect "$tmp/one.bag" --db "$tmp/bag.vsgdb" --all-references --topic "$topic"
check detect-bag-wrong-topic 1 "one.bag: topic /nope: no such topic" -- \
  "$bin" detect "$tmp/one.bag" --db "$tmp/bag.vsgdb" --topic /nope
check features-bag 0 "one.bag: [0-9]+ keypoints" -- "$bin" features detect "$tmp/one.bag" --topic "$topic" --out "$tmp/fb.yml"
for c in segment "db build --object water_bottle --out $tmp/y.vsgdb" "detect --db $tmp/bag.vsgdb"; do
  check "bag-unknown-camera-profile-${c%% *}" 1 "unknown camera profile 'nope'; known camera profiles: .*kinect_v1" -- \
    bash -c "\"$bin\" $c \"$tmp/one.bag\" --topic $topic --camera-profile nope"
done
# The viewer reads the bag too (under a virtual display, where xvfb-run exists).
if [ -n "$viewer" ] && command -v xvfb-run >/dev/null; then
  check viewer-bag 0 "wrote .*view.png \(640x480\): ROS bag .*one.bag, PointCloud2 /camera/depth_registered/points" -- \
    xvfb-run -a "$viewer" "$tmp/one.bag" --screenshot "$tmp/view.png"
else
  echo "note: viewer-bag not run (no viewer binary given or no xvfb-run)"
fi
# Errors name the file and the topic; a failed record leaves no bag behind.
check no-such-topic 1 "one.bag: topic /nope: no such topic; the bag has .*/camera/depth_registered/points" -- \
  "$bin" info "$tmp/one.bag" --topic /nope
check wrong-type 1 "one.bag: topic /camera/depth_registered/camera_info: holds sensor_msgs/CameraInfo" -- \
  "$bin" info "$tmp/one.bag" --topic /camera/depth_registered/camera_info
head -c 100000 "$tmp/one.bag" > "$tmp/cut.bag"
check truncated-bag 1 "cut.bag" -- "$bin" info "$tmp/cut.bag"
printf 'not a bag' > "$tmp/text.bag"
check not-a-bag 1 "text.bag: not a readable ROS bag" -- "$bin" info "$tmp/text.bag"
check missing-bag 1 "nowhere.bag: no such file" -- "$bin" info "$tmp/nowhere.bag"
# A fuzzing finding (tests/fuzz/regressions/bag, less its selector byte): corrupt
# lengths made rosbag allocate gigabytes; now an error naming the byte and field.
tail -c +2 "$(dirname "${BASH_SOURCE[0]}")/../../fuzz/regressions/bag/index_header_len_1377858145" > "$tmp/fuzzed.bag"
check corrupt-bag 1 "fuzzed.bag: corrupt or truncated ROS bag: .* at byte [0-9]+: header_len [0-9]+ runs past the end of the file" -- \
  timeout 10 "$bin" info "$tmp/fuzzed.bag"
check topic-on-pcd 1 "only ROS bags" -- "$bin" info "$tmp/demo/frame" --topic /x
check record-needs-output 1 "--out FOLDER .* --to-bag" -- "$bin" record --source "$tmp/demo/frame"
check record-bad-source 1 "cut.bag" -- "$bin" record --source "$tmp/cut.bag" --to-bag "$tmp/never.bag"
check record-left-nothing 1 "" -- bash -c "ls -A '$tmp' | grep -qE '^(\.tmp-)?never\.bag'"

echo "rosbag cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
