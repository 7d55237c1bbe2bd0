#!/bin/bash
# A grasp campaign spread over a Slurm job array: array task i runs shard i/N
# of `vsgrasp trials` into OUT/shard<i>; `vsgrasp trials merge` combines them.
#
#   sbatch scripts/slurm_trials.sh          (from the repository, after scripts/setup.sh)
#   ... when every task has ended:
#   build/bin/vsgrasp trials merge camp40/shard* --out camp40
#
# With no settings this is Table II's campaign: both methods, 40 mm model
# error, 50 trials per method from seed 1, 10 shards of 2 CPUs. Everything is
# read from the environment (sbatch passes the caller's environment on):
#   VSGRASP_BIN          vsgrasp binary          (build/bin/vsgrasp, relative to the submit folder)
#   VSGRASP_OUT          campaign folder         (camp40; shard i goes to OUT/shard<i>)
#   VSGRASP_METHOD       nvgg, vgg or both       (both)
#   VSGRASP_MODEL_ERROR  mm                      (40)
#   VSGRASP_TRIALS       trials per method       (50)
#   VSGRASP_SEED         seed of trial 0         (1; trial k uses seed + k)
#   VSGRASP_SHARDS       N, the number of shards (10, as --array=1-10 below)
#   VSGRASP_JOBS         trials run at once      (the task's --cpus-per-task, else 2)
#   VSGRASP_TRIALS_ARGS  further `vsgrasp trials` flags, split on spaces
#                        (e.g. "--object water_bottle --trial-timeout 600");
#                        arguments after the script's name are appended too.
# An --array or --cpus-per-task given to sbatch overrides the header below;
# keep VSGRASP_SHARDS equal to the campaign's N (to rerun shards 3 and 7 of 10:
# sbatch --array=3,7 scripts/slurm_trials.sh, VSGRASP_SHARDS stays 10).
#   VSGRASP_TRIALS=4 VSGRASP_METHOD=vgg VSGRASP_SHARDS=2 VSGRASP_OUT=small \
#     sbatch --array=1-2 --cpus-per-task=1 scripts/slurm_trials.sh
#
# Build the reference database before submitting (any `build/bin/vsgrasp
# grasp` run does), so that the tasks find it in the cache ($VSGRASP_CACHE_DIR,
# else ~/.cache/vsgrasp) instead of all building it.
#
# Tested against a real one-node Slurm (slurmctld + slurmd + munged started in
# a temporary folder): ctest -R slurm.campaign (tests/slurm/test_slurm.sh)
# runs a small campaign through this script and checks that the merged shards
# equal the same seeds run locally.
#SBATCH --job-name=vsgrasp-trials
#SBATCH --array=1-10
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
task="${SLURM_ARRAY_TASK_ID:?not a Slurm array task: submit with sbatch (--array=1-N)}"
bin="${VSGRASP_BIN:-build/bin/vsgrasp}"
out="${VSGRASP_OUT:-camp40}"
shards="${VSGRASP_SHARDS:-10}"
if ! [[ "$shards" =~ ^[1-9][0-9]*$ ]] || [ "$task" -gt "$shards" ]; then
  echo "slurm_trials: array task $task does not fit VSGRASP_SHARDS=$shards (the shard count N; tasks are 1..N)" >&2
  exit 2
fi
read -r -a extra <<< "${VSGRASP_TRIALS_ARGS:-}"
cmd=("$bin" trials --method "${VSGRASP_METHOD:-both}" --model-error "${VSGRASP_MODEL_ERROR:-40}"
     --trials "${VSGRASP_TRIALS:-50}" --seed "${VSGRASP_SEED:-1}"
     --shard "${task}/${shards}" --jobs "${VSGRASP_JOBS:-${SLURM_CPUS_PER_TASK:-2}}"
     --out "${out}/shard${task}" "${extra[@]}" "$@")
echo "slurm_trials: job ${SLURM_ARRAY_JOB_ID:-?} task $task on $(hostname -s): ${cmd[*]}" >&2
exec "${cmd[@]}"
