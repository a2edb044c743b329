#!/bin/bash
# A Monte Carlo campaign of the ALV pitch study as a Slurm job array: 16 shards of 2 cores.
# Submit:  sbatch deploy/slurm-campaign.sh
# Merge:   sbatch --dependency=afterok:<array job id> --wrap "alv-pitch merge shards/* --out campaign"
#SBATCH --job-name=alv-mc
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=logs/alv-mc-%a.log
set -euo pipefail
SHARDS=16            # must equal the size of --array
RUNS=100000
SEED=2026
mkdir -p shards logs
# Slurm's array index is 0-based; alv-pitch's shards are numbered 1..N.
K=$((SLURM_ARRAY_TASK_ID + 1))
alv-pitch --scenario scenario.toml monte-carlo --law both --runs "$RUNS" --seed "$SEED" \
  --threads "$SLURM_CPUS_PER_TASK" --shard "${K}/${SHARDS}" \
  --out "shards/${K}"
