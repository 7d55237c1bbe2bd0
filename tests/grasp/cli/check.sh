# Sourced by the command-line suites: a temporary folder, the pass/fail counts
# and `check`, which runs a command and matches its exit code and output.
# VSGRASP_CHECK_TIMES=FILE: each check appends "SECONDS NAME" to FILE (where a
# suite's time goes, e.g. under ASan).
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
check() {  # check NAME EXPECTED_EXIT PATTERN -- command...
  local name="$1" want="$2" pattern="$3"; shift 4
  local t0; t0=$(date +%s.%N)
  local out; out="$("$@" 2>&1)"; local rc=$?
  # LeakSanitizer's own stop-the-world tracer can crash at a process's exit (a fault
  # of the sanitizer runtime, not a leak report: google/sanitizers#1353; here the D4xx
  # `sim snapshot`, see docs/testing.md). Then, and said: the command runs again with
  # ASan and UBSan as before but without the leak check; any other failure stands.
  if [ "$rc" -ne "$want" ] && grep -q "Tracer caught signal" <<<"$out" &&
     grep -q "LeakSanitizer has encountered a fatal error" <<<"$out"; then
    echo "check $name: LeakSanitizer's tracer crashed at exit (not a leak report); run again without the leak check"
    out="$(ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" "$@" 2>&1)"; rc=$?
  fi
  if [ "$rc" -eq "$want" ] && grep -qE -- "$pattern" <<<"$out"; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1)); echo "FAIL $name: exit $rc (want $want), output:"; echo "$out" | head -20
  fi
  if [ -n "${VSGRASP_CHECK_TIMES:-}" ]; then
    awk -v t0="$t0" -v t1="$(date +%s.%N)" -v n="$name" 'BEGIN { printf "%.2f %s\n", t1 - t0, n }' >> "$VSGRASP_CHECK_TIMES"
  fi
}
