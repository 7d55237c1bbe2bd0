#!/usr/bin/env bash
# Same seed, same outcome? Runs each trial twice: directly (`vsgrasp grasp`) and
# through the ROS 1 bridge (`vsgrasp ros-sim` + `vsgrasp ros`, in lockstep, on a
# rosmaster of its own on a free port), and prints both outcomes per seed, the
# number that agree, and the bridge's added latency per frame (frame published ->
# its commands and state received, minus the task's own step time): the benchmark
# of issue 17's "≤ 5 ms median".
#   scripts/ros_compare.sh [VSGRASP] [FIRST_SEED] [TRIALS] [-- extra trial options, e.g. --model-error 40]
# Exit 0 when at least 9 in 10 agree (issue 17's target), 1 otherwise, 77 without rosmaster.
set -euo pipefail
vsgrasp="${1:-build/bin/vsgrasp}"
first="${2:-1}"
trials="${3:-10}"
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
extra=("$@")
[ ${#extra[@]} -eq 0 ] && extra=(--model-error 40)
command -v rosmaster >/dev/null || { echo "ros_compare: rosmaster not installed (python3-rosmaster)"; exit 77; }
work="$(mktemp -d)"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$port" ROS_HOME="$work/ros_home" ROS_LOG_DIR="$work/ros_log"
rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
master=$!
trap 'kill $master 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 50); do python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').getPid('/c')" >/dev/null 2>&1 && break; sleep 0.1; done
# The simulated robot's clock is ROS time (/clock): the bridge's timeouts then run on
# simulated time, which stands still while the lockstep waits (as in a launch file).
python3 -c "import xmlrpc.client as x; x.ServerProxy('$ROS_MASTER_URI').setParam('/setup', '/use_sim_time', True)"
agree=0
printf "%-5s %-22s %-22s %s\n" seed direct ros "the bridge's added latency per frame (ros-sim)"
for seed in $(seq "$first" $((first + trials - 1))); do
  direct=$("$vsgrasp" grasp --seed "$seed" "${extra[@]}" --quiet --no-clouds --out "$work/g$seed" --json 2>/dev/null |
           python3 -c 'import json,sys; print(json.load(sys.stdin)["outcome"])' 2>/dev/null || echo "(failed)")
  "$vsgrasp" ros-sim --seed "$seed" "${extra[@]}" --quiet >"$work/sim$seed.log" 2>&1 &
  sim=$!
  "$vsgrasp" ros --sim-database --seed "$seed" $(printf '%s\n' "${extra[@]}" | grep -A1 -- '--model-error' | tr '\n' ' ') --quiet \
    >"$work/ros$seed.log" 2>&1 || true
  wait $sim || true
  ros=$(sed -n 's/^ros-sim: outcome on [^:]*: //p' "$work/sim$seed.log")
  answer=$(sed -n 's/^ros-sim: added latency .* minus the task.s step) //p' "$work/sim$seed.log")
  [ "$direct" = "$ros" ] && agree=$((agree + 1))
  printf "%-5s %-22s %-22s %s\n" "$seed" "$direct" "${ros:-(none)}" "$answer"
done
echo "same outcome: $agree of $trials"
[ $((agree * 10)) -ge $((trials * 9)) ]
