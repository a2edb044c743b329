#!/bin/bash
# One array task of a sharded campaign on Slurm: shard SLURM_ARRAY_TASK_ID + 1 of
# ALV_SHARDS (or SLURM_ARRAY_TASK_COUNT), by the one command line of deploy/shard.sh (the campaign's
# parameters: see there). Submit with deploy/slurm-submit.sh, which makes the directories
# Slurm writes the logs into before Slurm opens them, submits the array and the merge that
# waits for it, and prints both job ids.
#SBATCH --job-name=alv-mc
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail
# Slurm runs a copy of this script from its spool directory: the recipe's own directory
# comes from the submit script.
: "${ALV_DEPLOY:?set by deploy/slurm-submit.sh: the directory of deploy/shard.sh}"
export ALV_THREADS="${ALV_THREADS:-${SLURM_CPUS_PER_TASK:-0}}"
exec sh "$ALV_DEPLOY/shard.sh" "$SLURM_ARRAY_TASK_ID" "${ALV_SHARDS:-$SLURM_ARRAY_TASK_COUNT}"
