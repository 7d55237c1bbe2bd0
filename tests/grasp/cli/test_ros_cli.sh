#!/usr/bin/env bash
# The ROS 1 bridge against real ROS processes: a rosmaster of its own on a free
# port, `vsgrasp ros-sim` (the simulated robot as a ROS node: rendered frames,
# tf, joint states, the referee; obeys pose, gripper, stop and pan-tilt
# commands with the simulated arm's error) and `vsgrasp ros` (the task as a
# node). A grasp completes with its outcome on /vsgrasp/outcome, the same as
# the direct run of the seed, from images and from an organised PointCloud2;
# a camera that dies stops the arm within 0.5 s; no master and bad configs are
# errors that name them.
# Usage: test_ros_cli.sh VSGRASP_BINARY. Exit 77 (skipped) without rosmaster or
# without the bridge (VSGRASP_WITH_ROS=OFF).
set -u
bin="$1"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

# `vsgrasp NAME --help` exits 0 even for a subcommand that does not exist (CLI11
# prints the top-level help), so look for NAME in the list of subcommands.
has_subcommand() { "$bin" --help 2>/dev/null | grep -qE "^  $1( |\$)"; }
if ! has_subcommand ros; then
  echo "skipped: this vsgrasp was built without the ROS 1 bridge (VSGRASP_WITH_ROS=OFF)"; exit 77
fi
if ! has_subcommand ros-sim; then
  echo "skipped: this vsgrasp has no ros-sim (built without the simulation, VSGRASP_WITH_SIM=OFF)"; exit 77
fi
if ! command -v rosmaster >/dev/null; then
  echo "skipped: rosmaster is not installed (Debian's python3-rosmaster; scripts/setup.sh installs it)"; exit 77
fi
# In a sanitizer build (scripts/sanitizers/env.sh) the ROS processes run under
# LeakSanitizer as every other: the bridge and ros-sim call ros::shutdown() when
# their node ends, so roscpp's threads have stopped when the leak check runs.
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
port=$(free_port)
export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_HOME="$tmp/ros_home" ROS_LOG_DIR="$tmp/ros_log"
rosmaster --core -p "$port" >"$tmp/master.log" 2>&1 &
master=$!
trap 'kill $master 2>/dev/null; rm -rf "$tmp"' EXIT
up=0
for _ in $(seq 100); do
  python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').getPid('/t')" >/dev/null 2>&1 && { up=1; break; }
  sleep 0.1
done
if [ "$up" != 1 ]; then echo "skipped: rosmaster did not start on port $port:"; cat "$tmp/master.log"; exit 77; fi
# The simulated robot's clock is ROS time (/clock): the bridge's timeouts then run on
# simulated time, which stands still while the lockstep waits (as in a launch file).
python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').setParam('/setup', '/use_sim_time', True)"

# A grasp over ROS: ros-sim and the bridge run side by side; ros-sim prints the outcome it read on the topic.
ros_pair() {  # ros_pair NAME ROS_CONFIG SIM_OPTIONS... ; leaves $tmp/NAME.sim and $tmp/NAME.ros
  local name="$1" cfg="$2"; shift 2
  "$bin" ros-sim --ros-config "$cfg" --seed 2 --model-error 40 --quiet "$@" >"$tmp/$name.sim" 2>&1 &
  local sim=$!
  "$bin" ros --ros-config "$cfg" --sim-database --seed 2 --model-error 40 --quiet >"$tmp/$name.ros" 2>&1
  echo "bridge exit $?" >>"$tmp/$name.ros"
  wait $sim; echo "ros-sim exit $?" >>"$tmp/$name.sim"
  # In the sanitizer build: no report from either node (LeakSanitizer runs at their exit).
  check "$name-no-sanitizer-report" 1 "" -- grep -E "ERROR: (Leak|Address)Sanitizer|runtime error:" "$tmp/$name.ros" "$tmp/$name.sim"
  check "$name-ros-sim-exit" 0 "ros-sim exit 0" -- cat "$tmp/$name.sim"
}
direct=$("$bin" grasp --seed 2 --model-error 40 --quiet --no-clouds --out "$tmp/direct" --json |
         python3 -c 'import json,sys; print(json.load(sys.stdin)["outcome"])')
check direct-run 0 "^(object|gripper|grasping|lifting)" -- echo "$direct"
cfg="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)/configs/ros.yaml"
ros_pair images "$cfg"
check images-outcome-on-topic 0 "ros-sim: outcome on /vsgrasp/outcome: $direct\$" -- cat "$tmp/images.sim"
check images-lockstep 0 "ros-sim: [0-9]+ frames in lockstep" -- cat "$tmp/images.sim"
check images-bridge-exit 0 "outcome: $direct after .*|bridge exit (0|4)" -- cat "$tmp/images.ros"

sed 's/^  input: images /  input: cloud  /' "$cfg" >"$tmp/ros_cloud.yaml"
check cloud-config 0 "input: cloud" -- grep "input: cloud" "$tmp/ros_cloud.yaml"
# The CameraInfo comes 0.5 s (simulated) after the first cloud, as a driver's may: the first
# clouds wait for it up to camera.timeout_s, then get intrinsics fitted to their XYZ grid.
ros_pair cloud "$tmp/ros_cloud.yaml" --camera-info-delay 0.5
check cloud-late-camera-info-fitted 0 "no camera_info on /camera/color/camera_info within 0.30 s of the first cloud: intrinsics fitted" -- cat "$tmp/cloud.ros"
check cloud-outcome-on-topic 0 "ros-sim: outcome on /vsgrasp/outcome: $direct\$" -- cat "$tmp/cloud.sim"

# The camera dies mid-approach: the bridge's watchdog (camera.timeout_s 0.3 s) stops the arm.
ros_pair dead "$cfg" --camera-dies-at 2.0
# Robot time (the simulation's clock, /clock): on a loaded machine the simulator runs slower than the wall.
stop_s=$(sed -n 's/^ros-sim: arm stop command \([0-9.]*\) s (simulated) after the camera.s last frame.*/\1/p' "$tmp/dead.sim")
check dead-camera-stop-reported 0 "arm stop command [0-9.]+ s \(simulated\) after" -- cat "$tmp/dead.sim"
check dead-camera-stop-within-0.5s 0 "" -- python3 -c "import sys; sys.exit(0 if 0 <= float('${stop_s:-9}') < 0.5 else 1)"
check dead-camera-error-names-topics 0 "camera 'ros /camera/color/image_raw': no frame for 0.3.* s on /camera/color/image_raw" -- cat "$tmp/dead.ros"
check dead-camera-bridge-exit 0 "bridge exit 1" -- cat "$tmp/dead.ros"
check dead-camera-outcome 0 "outcome on /vsgrasp/outcome: error: camera" -- cat "$tmp/dead.sim"

# The paper's mount driven directly (pan_tilt.driver: dynamixel) on a simulated servo bus, the rest over ROS:
# the bridge configures and activates it, and the camera's death stops arm and mount.
sed -e 's/^  driver: topics /  driver: dynamixel /' -e "s|^  dynamixel_config: pan_tilt_dynamixel.yaml|  dynamixel_config: $(dirname "$cfg")/pan_tilt_dynamixel.yaml|" "$cfg" >"$tmp/ros_dxl.yaml"
"$bin" ros-sim --ros-config "$tmp/ros_dxl.yaml" --seed 2 --quiet --camera-dies-at 1.0 >"$tmp/dxl.sim" 2>&1 &
dxl=$!
check dynamixel-mount 1 "pan-tilt pan-tilt /dev/pts/[0-9]+.*|no frame for 0.3" -- \
  "$bin" ros --ros-config "$tmp/ros_dxl.yaml" --simulated-bus --sim-database --seed 2
wait $dxl
check dynamixel-mount-arm-stopped 0 "arm stop command [0-9.]+ s \(simulated\) after" -- cat "$tmp/dxl.sim"
check simulated-bus-needs-dynamixel 1 "--simulated-bus is for pan_tilt.driver: dynamixel" -- \
  "$bin" ros --simulated-bus --sim-database

# Live topics as frame sources: segment and info on ros-sim's images, free-running (real time).
"$bin" ros-sim --free-running --connect-timeout 0 --max-time 6 --quiet >"$tmp/live.sim" 2>&1 &
live=$!
check segment-live-topic 0 '"rois"' -- \
  "$bin" segment "ros:/camera/color/image_raw,/camera/aligned_depth_to_color/image_raw" --object water_bottle --json
check info-live-cloud-topic-absent 1 "ros:/no/points: .*no frame for 10" -- timeout 30 "$bin" info "ros:/no/points"
kill $live 2>/dev/null; wait $live 2>/dev/null
# A PointCloud2 topic with no CameraInfo at all (as in many recorded bags): intrinsics from the XYZ grid.
"$bin" ros-sim --ros-config "$tmp/ros_cloud.yaml" --no-camera-info --free-running --connect-timeout 0 --max-time 8 \
  --quiet >"$tmp/live_cloud.sim" 2>&1 &
live=$!
"$bin" segment "ros:/camera/depth_registered/points" --object water_bottle --json >"$tmp/seg_cloud.out" 2>&1
echo "segment exit $?" >>"$tmp/seg_cloud.out"
kill $live 2>/dev/null; wait $live 2>/dev/null
check segment-cloud-without-camera-info 0 '"rois"' -- cat "$tmp/seg_cloud.out"
check segment-cloud-intrinsics-fitted 0 "no camera_info on /camera/depth_registered/camera_info within 2.00 s of the first cloud: intrinsics fitted" -- cat "$tmp/seg_cloud.out"
check segment-cloud-exit 0 "segment exit 0" -- cat "$tmp/seg_cloud.out"

# Errors that name what is wrong.
dead_port=$(free_port)
check no-master 1 "no ROS master answers at ROS_MASTER_URI=http://127.0.0.1:$dead_port" -- \
  env ROS_MASTER_URI="http://127.0.0.1:$dead_port" "$bin" ros --sim-database --master-timeout 0.3 --quiet
sed -i 's/^  input: cloud  /  input: depth  /' "$tmp/ros_cloud.yaml"
check bad-input 1 "ros_cloud.yaml.*camera.input" -- "$bin" ros --ros-config "$tmp/ros_cloud.yaml" --sim-database
sed 's/^  timeout_s: 0.3 /  timeout_s: -1  /' "$cfg" >"$tmp/ros_bad_timeout.yaml"
check bad-timeout 1 "ros_bad_timeout.yaml.*camera.timeout_s" -- "$bin" ros --ros-config "$tmp/ros_bad_timeout.yaml" --sim-database
check no-database 1 "give one of --database FILE .* or --sim-database" -- "$bin" ros
check no-config 1 "nope.yaml" -- "$bin" ros --ros-config "$tmp/nope.yaml" --sim-database
check sim-bad-camera-info-delay 105 "--camera-info-delay.*-1" -- "$bin" ros-sim --camera-info-delay -1 --connect-timeout 0.5 --quiet
check sim-no-bridge 1 "no .vsgrasp ros. connected within 0.5" -- "$bin" ros-sim --connect-timeout 0.5 --quiet

echo "cli.ros: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
