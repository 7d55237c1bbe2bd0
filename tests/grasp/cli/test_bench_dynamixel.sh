#!/usr/bin/env bash
# `vsgrasp bench dynamixel`: its figures checked against what the simulated bus
# can physically give. At B bit/s with 10 bit times a byte, one round trip is
# a Sync Write of two goal positions (24 bytes), a Sync Read of two present
# positions (16 bytes) and two status packets (15 bytes each): 70 bytes, so no
# round trip is shorter than 700 bit times (0.70 ms at 1 Mbit/s) and the rate
# cannot exceed B / 700. A round trip without a retry got both replies within
# the driver's timeout each (timeout_s, configs/pan_tilt_dynamixel.yaml). On a
# clean bus nothing fails or is rejected, and the servos receive two packets per
# round trip, one more per retry, plus the fixed bring-up and shutdown traffic.
# A retry there is a reply later than timeout_s (20 ms): the simulated servos are
# a thread of this process, which a loaded machine can hold up that long (once in
# 839 round trips during CI's ctest -j2, 2026-12-25). More than 1 % of the round
# trips repeated is no longer a stall but a driver that loses its replies.
# Usage: test_bench_dynamixel.sh VSGRASP_BINARY SOURCE_DIR
set -u
bin="$1"; src="$2"
seconds=1
setup_packets=15  # bring-up (configure, activate) and deactivate of two servos: a fixed sequence of the driver (measured)
timeout_s="$(awk '$1 == "timeout_s:" { print $2 }' "$src/configs/pan_tilt_dynamixel.yaml")"
out="$("$bin" bench dynamixel --seconds "$seconds" 2>&1)"; rc=$?
echo "$out"
if [ "$rc" -ne 0 ]; then echo "FAIL bench.dynamixel: exit $rc"; exit 1; fi

awk -v seconds="$seconds" -v timeout_s="$timeout_s" -v setup="$setup_packets" '
  /^bench dynamixel: .* on .*, [0-9]+ bit\/s/ { for (i = 1; i <= NF; ++i) if ($(i + 1) == "bit/s") baud = $i }
  /^round trips / { n = $(NF - 3); elapsed = $(NF - 1) }
  /^rate: / { rate = $2 }
  /^round trip: median / { median = $4; p99 = $7 }
  /^retries: / { retries = $2 + 0; failures = $5 + 0 }
  /^bus: / { received = $2; rejected = $6 }
  function fail(what) { print "FAIL bench.dynamixel: " what; bad = 1 }
  END {
    if (baud == "" || n == "" || rate == "" || median == "" || received == "") { fail("a figure is missing from the output"); exit 1 }
    wire_ms = 700 * 1000.0 / baud
    if (n < 1) fail("no round trip")
    if (elapsed < seconds || elapsed > seconds + 2 * timeout_s + 0.5) fail("ran " elapsed " s, asked for " seconds " s")
    # elapsed is printed to 10 ms: 1 % is its rounding at 1 s
    if (rate > 1.01 * n / elapsed || rate < 0.99 * n / elapsed) fail("rate " rate " Hz is not " n " round trips / " elapsed " s")
    if (median < wire_ms) fail("median round trip " median " ms is below the wire time of 70 bytes at " baud " bit/s (" wire_ms " ms)")
    if (rate > 1000.0 / wire_ms) fail("rate " rate " Hz is above what the line carries (" 1000.0 / wire_ms " Hz)")
    if (p99 < median) fail("p99 " p99 " ms below the median " median " ms")
    if (p99 > 2000 * timeout_s) fail("p99 round trip " p99 " ms is longer than two status timeouts (" 2000 * timeout_s " ms) without a retry")
    if (failures != 0) fail("failures " failures " on a clean bus")
    if (retries > n / 100) fail("retries " retries " in " n " round trips on a clean bus (more than 1 %)")
    if (rejected != 0) fail(rejected " packets rejected by the servos on a clean bus")
    if (received != 2 * n + setup + retries)
      fail("the servos received " received " packets, expected 2 x " n " round trips + " setup " + " retries " retries")
    if (!bad) printf "bench.dynamixel: %d round trips, median %.3f ms >= wire time %.3f ms, p99 %.3f ms <= %.0f ms, %d retries\n", n, median, wire_ms, p99, 2000 * timeout_s, retries
    exit bad
  }' <<<"$out"
