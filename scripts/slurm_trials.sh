#!/bin/bash
# A grasp campaign spread over a Slurm job array: each task runs one shard.
#   sbatch scripts/slurm_trials.sh            (from the repository, after scripts/setup.sh)
# When every task has ended:
#   build/bin/vsgrasp trials merge camp40/shard* --out camp40
# Build the reference database before submitting (any `build/bin/vsgrasp grasp`
# run does), so that the tasks find it in the cache instead of all building it.
#SBATCH --job-name=vsgrasp-trials
#SBATCH --array=1-10
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
shards=10
build/bin/vsgrasp trials --method both --model-error 40 --trials 50 \
  --shard "${SLURM_ARRAY_TASK_ID}/${shards}" --jobs "${SLURM_CPUS_PER_TASK:-2}" \
  --out "camp40/shard${SLURM_ARRAY_TASK_ID}"
