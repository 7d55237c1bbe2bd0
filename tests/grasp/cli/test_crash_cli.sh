#!/usr/bin/env bash
# A crash leaves a trace: SIGSEGV sent to a running `vsgrasp grasp` makes it write
# the signal, its thread and a backtrace to standard error and to crash.txt in its
# run folder, and it still dies of the signal; `vsgrasp trials` names the trial
# whose process died, points at its crash.txt and adds the symbolised frames.
# Usage: test_crash_cli.sh VSGRASP_BINARY
set -u
bin="$1"
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

# Waits (at most 60 s) until FILE has a line matching PATTERN.
await_line() {
  for _ in $(seq 600); do grep -qE "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}

# 1. One grasp, killed in the middle of its task (after its first progress line).
"$bin" grasp --seed 3 --out "$tmp/run" >"$tmp/grasp.out" 2>"$tmp/grasp.err" &
pid=$!
check grasp-started 0 "" -- await_line "$tmp/grasp.out" '^\[ *[0-9.]+ s\]'
kill -SEGV "$pid"
wait "$pid"; rc=$?
check grasp-dies-of-sigsegv 0 "^139$" -- echo "$rc"
check grasp-stderr-names-signal 0 "vsgrasp: fatal signal 11 SIGSEGV \(segmentation fault\), sent by process" -- cat "$tmp/grasp.err"
check grasp-stderr-points-at-report 0 "crash report: .*/run/crash.txt" -- cat "$tmp/grasp.err"
check crash-txt-signal 0 "fatal signal 11 SIGSEGV" -- cat "$tmp/run/crash.txt"
check crash-txt-thread 0 "^thread [0-9]+ '.*' \(the main thread\) of process $pid" -- cat "$tmp/run/crash.txt"
# At least one of our own functions among the frames (mangled: exported by -rdynamic).
check crash-txt-vsgrasp-frame 0 "^[^ ]*vsgrasp\(_ZN7vsgrasp" -- sed -n '/^backtrace/,/^memory map/p' "$tmp/run/crash.txt"
check no-run-record-after-crash 1 "" -- test -e "$tmp/run/result.json"

# 2. The same seen from a campaign: the trial's process killed, the campaign names it.
"$bin" trials --trials 1 --jobs 1 --out "$tmp/camp" >"$tmp/camp.out" 2>"$tmp/camp.err" &
camp=$!
trial_dir="$tmp/camp/trials/water_bottle_vgg_000_seed1"
child=""
for _ in $(seq 600); do
  child=$(pgrep -f -- "--out $trial_dir" | head -1)
  [ -n "$child" ] && break
  sleep 0.1
done
check trial-started 0 "" -- test -n "$child"
sleep 3  # well inside the task (a trial takes 10 s or more)
kill -SEGV "$child"
wait "$camp"; rc=$?
check trials-exit-1 0 "^1$" -- echo "$rc"
check trials-names-crashed-trial 0 "trials: water_bottle_vgg_000_seed1: trial process died of signal 11 \(Segmentation fault\); backtrace in .*/water_bottle_vgg_000_seed1/crash.txt" -- cat "$tmp/camp.err"
check trial-crash-txt-symbolised 0 "^  #[0-9]+ vsgrasp::" -- sed -n '/^symbolised backtrace/,/^memory map/p' "$trial_dir/crash.txt"
check results-record-error 0 '"outcome": *"error"' -- cat "$tmp/camp/results.json"

echo "cli.crash: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
