#!/usr/bin/env bash
# scripts/slurm_trials.sh on a real Slurm: a private one-node cluster (munged,
# slurmctld, slurmd) in a temporary folder, on free ports with its own munge
# socket and key, so that it never meets a system Slurm. A small campaign goes
# through the job array, its shards are merged, and the result must equal the
# same seeds run locally with `vsgrasp trials` (trials are deterministic per
# seed; only wall-clock times may differ).
# Usage: test_slurm.sh VSGRASP_BINARY SOURCE_DIR
# Exit 77 (ctest's skip) when the cluster cannot run here, saying why.
# Every wait has a deadline; the daemons are stopped and the folder removed on exit.
set -uo pipefail
bin="$(realpath -m "$1")"; src="$(realpath -m "$2")"  # the jobs start in another folder
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# Every setting differs from slurm_trials.sh's default, so a setting the
# script failed to pass on would change the campaign and fail the comparison.
trials=4 method=vgg model_error=20 seed=7 shards=2
stage_timeout_s=360  # per stage; with the 80 s of start-up below the ctest TIMEOUT (900 s)

skip() { echo "SKIP slurm.campaign: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root (slurmd runs as root to start the jobs; this runs as uid $(id -u))"
for c in munged slurmctld slurmd sbatch sinfo squeue scontrol scancel python3 timeout; do
  command -v "$c" >/dev/null || skip "'$c' not found (Debian: apt-get install slurm-wlm munge; scripts/setup.sh does)"
done
[ -x "$bin" ] || { echo "FAIL slurm.campaign: $bin is not an executable"; exit 1; }

tmp="$(mktemp -d)"
pids=()   # daemons, in start order
job=""
failed=0
show_logs() {
  for f in "$tmp"/log/*.log "$tmp"/work/*.out; do
    [ -f "$f" ] && { echo "--- $f (last 15 lines)"; tail -n 15 "$f"; }
  done
}
cleanup() {
  [ -n "$job" ] && scancel "$job" 2>/dev/null
  [ "$failed" = 1 ] && show_logs
  local i p
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do   # slurmd, slurmctld, then munged
    p="${pids[i]}"
    kill -TERM "$p" 2>/dev/null || continue
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { failed=1; echo "FAIL slurm.campaign: $*"; exit 1; }
# wait_for SECONDS COMMAND...: polls COMMAND every 0.5 s until it succeeds;
# fails at the deadline or as soon as a daemon has died.
wait_for() {
  local deadline=$((SECONDS + $1)) p; shift
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null || return 1; done
    sleep 0.5
  done
}

mkdir -p "$tmp"/{munge,sock,log,state,spool,work}
# munged wants its socket's folders searchable by all, its key private.
chmod 711 "$tmp"; chmod 755 "$tmp/sock"; chmod 700 "$tmp/munge"

# munge: a fresh key and a private socket.
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/sock/munge.socket"
munged --foreground --socket="$socket" --key-file="$tmp/munge/munge.key" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.out" 2>&1 &
pids+=($!)
if ! wait_for 20 test -S "$socket"; then
  cat "$tmp/log/munged.out" "$tmp/log/munged.log" 2>/dev/null | tail -n 5
  skip "munged did not start (its log is above)"
fi

# Two free TCP ports (the kernel's choice), so a system Slurm's 6817/6818 stay untouched.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host="$(hostname -s)"
# The node line as slurmd sees the hardware (CPUs, sockets, cores, memory): a
# node configured with more than it has would be drained.
node_hw="$(slurmd -C 2>/dev/null | head -n 1 | tr ' ' '\n' | grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore|RealMemory)=' | tr '\n' ' ')"
[ -n "$node_hw" ] || node_hw="CPUs=$(nproc)"
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=vsgrasptest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 $node_hw State=UNKNOWN
PartitionName=vsgrasp Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
node_idle() { [ "$(sinfo -h -n "$host" -o %T 2>/dev/null)" = idle ]; }
if ! wait_for 60 node_idle; then
  for f in slurmctld slurmd; do tail -n 5 "$tmp/log/$f.out" "$tmp/log/$f.log" 2>/dev/null; done
  sinfo -N -l 2>&1 | tail -n 3
  skip "the one-node cluster did not come up within 60 s (node state '$(sinfo -h -n "$host" -o %T 2>/dev/null)'; logs above)"
fi
echo "slurm.campaign: cluster up ($host, slurmctld port $ctld_port, slurmd port $slurmd_port, $node_hw)"

# The local run first: it also builds the reference database into the cache
# the array tasks then read (they inherit this environment).
t0=$SECONDS
timeout "$stage_timeout_s" "$bin" trials --method "$method" --model-error "$model_error" --trials "$trials" \
  --seed "$seed" --jobs 2 --out "$tmp/local" >"$tmp/log/local.log" 2>&1
rc=$?
[ "$rc" = 0 ] || { tail -n 20 "$tmp/log/local.log"; fail "local run failed (exit $rc; 124: over $stage_timeout_s s)"; }
echo "slurm.campaign: local run of $trials trials: $((SECONDS - t0)) s"

t0=$SECONDS
job="$(cd "$tmp/work" && VSGRASP_BIN="$bin" VSGRASP_OUT="$tmp/slurm" VSGRASP_METHOD="$method" \
  VSGRASP_MODEL_ERROR="$model_error" VSGRASP_TRIALS="$trials" VSGRASP_SEED="$seed" VSGRASP_SHARDS="$shards" \
  VSGRASP_JOBS=1 sbatch --parsable --export=ALL --array=1-"$shards" --cpus-per-task=1 --time=00:15:00 \
  "$src/scripts/slurm_trials.sh")" || fail "sbatch refused the job"
job="${job%%;*}"
array_done() { [ -z "$(squeue -h -j "$job" -o %i 2>/dev/null)" ] && scontrol show job "$job" >/dev/null 2>&1; }
wait_for "$stage_timeout_s" array_done ||
  { squeue -j "$job"; fail "job array $job still queued or running after $stage_timeout_s s"; }
states="$(scontrol show job -o "$job" | grep -o 'JobState=[A-Z_]* .*ExitCode=[0-9:]*' | sed -E 's/ .* / /' | sort | uniq -c)"
echo "slurm.campaign: job array $job ($shards tasks): $((SECONDS - t0)) s; $(echo $states)"
n_ok="$(scontrol show job -o "$job" | grep -c 'JobState=COMPLETED .*ExitCode=0:0')"
[ "$n_ok" = "$shards" ] || fail "$n_ok of $shards array tasks completed with exit 0: $states"
for i in $(seq "$shards"); do
  grep -q "slurm_trials: job $job task $i " "$tmp"/work/slurm-"${job}_$i".out ||
    fail "task $i's log $tmp/work/slurm-${job}_$i.out lacks the script's start line"
done
job=""

"$bin" trials merge "$tmp"/slurm/shard* --out "$tmp/merged" >"$tmp/log/merge.log" 2>&1 ||
  { cat "$tmp/log/merge.log"; fail "vsgrasp trials merge failed"; }
grep -q "still missing" "$tmp/log/merge.log" && { cat "$tmp/log/merge.log"; fail "the merged shards miss trials"; }
python3 "$here/compare_campaigns.py" "$tmp/merged/results.json" "$tmp/local/results.json" "$trials" "$method" ||
  fail "the merged Slurm shards differ from the local run"

# The comparison has teeth: one figure changed in a shard must be reported.
mkdir -p "$tmp/bad/shard1"
python3 - "$tmp/slurm/shard1/results.json" "$tmp/bad/shard1/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
r["trials"][0]["true_final_error_mm"] += 0.5
json.dump(r, open(sys.argv[2], "w"))
PY
"$bin" trials merge "$tmp/bad/shard1" "$tmp"/slurm/shard[2-9]* --out "$tmp/bad/merged" >/dev/null 2>&1 ||
  fail "merge of the altered shard failed"
if python3 "$here/compare_campaigns.py" "$tmp/bad/merged/results.json" "$tmp/local/results.json" "$trials" "$method" \
  >"$tmp/log/bad.log"; then
  fail "a changed true_final_error_mm in shard 1 went unnoticed"
fi
grep -q "true_final_error_mm" "$tmp/log/bad.log" || { cat "$tmp/log/bad.log"; fail "the altered field was not named"; }
echo "slurm.campaign: PASS (an altered shard is reported: $(head -n 1 "$tmp/log/bad.log"))"
