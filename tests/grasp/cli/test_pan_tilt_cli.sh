#!/usr/bin/env bash
# `vsgrasp pan-tilt`, the mount's bring-up, as a user would run it: on the
# simulated servo bus (a pseudo-terminal), clipped goals, a missing port and
# bad config values named.
# Usage: test_pan_tilt_cli.sh VSGRASP_BINARY SOURCE_DIR
set -u
bin="$1"; src="$2"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"
cfg="$src/configs/pan_tilt_dynamixel.yaml"

check sim-move 0 "moving .*measured pan \+0\.(49|50)[0-9]+ tilt -0\.(19|20)[0-9]+ rad  commanded pan \+0\.5000 tilt -0\.2000 rad arrived within 0\.010 rad after [0-9.]+ s.*torque off" -- \
  bash -c "\"$bin\" pan-tilt --config \"$cfg\" --simulated-bus --goto 0.5,-0.2 | tr '\n' ' '"
# Beyond the limits: the command is clipped to them (pan 1.57, tilt 1.30 in the config) and still arrives.
check sim-clipped 0 "commanded pan \+1\.5700 tilt \+1\.3000 rad.*arrived" -- \
  bash -c "\"$bin\" pan-tilt --config \"$cfg\" --simulated-bus --goto 3,3 | tr '\n' ' '"
check sim-no-goto 0 "active .*torque off" -- bash -c "\"$bin\" pan-tilt --config \"$cfg\" --simulated-bus | tr '\n' ' '"
sed 's#^port: /dev/ttyUSB0 #port: /dev/vsgrasp-no-such-port #' "$cfg" > "$tmp/noport.yaml"
check no-port 1 "pan-tilt /dev/vsgrasp-no-such-port: cannot open the serial port" -- "$bin" pan-tilt --config "$tmp/noport.yaml"
sed 's#^baud_bps: 1000000 #baud_bps: 1234 #' "$cfg" > "$tmp/badbaud.yaml"
check bad-baud 1 "badbaud.yaml.*baud_bps" -- "$bin" pan-tilt --config "$tmp/badbaud.yaml" --simulated-bus
check no-config 1 "nowhere.yaml" -- "$bin" pan-tilt --config "$tmp/nowhere.yaml"
check goto-one-value 114 "goto" -- "$bin" pan-tilt --config "$cfg" --simulated-bus --goto 0.5
check bad-tolerance 105 "tolerance: Value 5 not in range" -- "$bin" pan-tilt --config "$cfg" --simulated-bus --tolerance 5

echo "cli.pan_tilt: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
