#!/usr/bin/env bash
# After a failed ctest of the sanitizer build: LeakSanitizer's own stop-the-world
# tracer can crash at a process's exit (google/sanitizers#1353: "Tracer caught
# signal 11" then "LeakSanitizer has encountered a fatal error"), a fault of the
# sanitizer runtime, not a leak report; seen in tests that render with Mesa. Each
# failed test whose output shows exactly that runs again with ASan and UBSan as
# before but without the leak check, and says so; any other failure stands.
# (tests/grasp/cli/check.sh does the same for the CLI checks.)
#   scripts/sanitizers/rerun_tracer_crashes.sh BUILD_DIR
# Exit 0 when every failed test was such a crash and passed again, else 1.
set -uo pipefail
dir="$1"
failed_list="$dir/Testing/Temporary/LastTestsFailed.log"
log="$dir/Testing/Temporary/LastTest.log"
if [ ! -s "$failed_list" ] || [ ! -s "$log" ]; then
  echo "rerun_tracer_crashes: no failed-test list in $dir/Testing/Temporary" >&2
  exit 1
fi
status=0
mapfile -t failed <"$failed_list"  # read whole: each rerun below rewrites the list
cp "$log" "$log.first"             # ... and the log
log="$log.first"
for line in "${failed[@]}"; do
  name="${line#*:}"
  # The test's output in LastTest.log: from its "N/M Test: NAME" line to its end time.
  output="$(awk -v n="$name" '
    $0 ~ /^[0-9]+\/[0-9]+ Test: / && substr($0, index($0, "Test: ") + 6) == n { on = 1 }
    on { print }
    on && index($0, "\"" n "\" end time:") == 1 { exit }' "$log")"
  if ! grep -q "Tracer caught signal" <<<"$output" ||
     ! grep -q "LeakSanitizer has encountered a fatal error" <<<"$output"; then
    echo "rerun_tracer_crashes: $name failed otherwise: it stands"
    status=1
    continue
  fi
  echo "rerun_tracer_crashes: $name: LeakSanitizer's tracer crashed at exit (not a leak report); run again without the leak check"
  pattern="^$(sed 's/[][\.*^$+?(){}|]/\\&/g' <<<"$name")\$"
  if ! ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" ctest --test-dir "$dir" --output-on-failure -R "$pattern"; then
    status=1
  fi
done
exit "$status"
