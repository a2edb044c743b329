#!/bin/bash
# Submits a sharded Monte Carlo campaign to Slurm: an array of ALV_SHARDS tasks (each one
# shard, deploy/slurm-campaign.sh) and the merge that runs once every task has succeeded.
# Works from any directory: OUT is relative to where it is run.
#
#   deploy/slurm-submit.sh [OUT]      OUT: the merged campaign's directory [campaign]
#
# The shards go to OUT.shards/k, the logs to OUT.logs/ (made here, before Slurm opens them).
# The campaign's parameters come from the environment (deploy/shard.sh: ALV_RUNS, ALV_SEED,
# ALV_LAW, ALV_SCENARIO, ALV_PITCH, ALV_THREADS) and ALV_SHARDS [16]. Extra sbatch options
# (a partition, an account) go in SBATCH_* variables, which sbatch reads itself. Prints
# "array <id>" and "merge <id>". A task that failed or was cancelled holds the merge back;
# resubmit it with `ALV_RESUBMIT=<index> deploy/slurm-submit.sh OUT`, which reruns that
# task alone and submits a merge that waits for it (cancel the merge held back with scancel).
set -euo pipefail
deploy=$(cd "$(dirname "$0")" && pwd)
out=${1:-campaign}
shards=${ALV_SHARDS:-16}
case $shards in
    '' | *[!0-9]* | 0) echo "slurm-submit: ALV_SHARDS must be a whole number >= 1, not '$shards'" >&2; exit 2 ;;
esac
mkdir -p "$out.shards" "$out.logs"
shards_dir=$(cd "$out.shards" && pwd)
if [ -n "${ALV_SCENARIO:-}" ]; then
    ALV_SCENARIO=$(cd "$(dirname "$ALV_SCENARIO")" && pwd)/$(basename "$ALV_SCENARIO")
fi
# The shards' count travels as ALV_SHARDS: a resubmitted task is an array of one.
export ALV_DEPLOY="$deploy" ALV_SHARDS_DIR="$shards_dir" ALV_SCENARIO="${ALV_SCENARIO:-}" ALV_SHARDS="$shards"
tasks="0-$((shards - 1))"
if [ -n "${ALV_RESUBMIT:-}" ]; then
    tasks=$ALV_RESUBMIT
fi
array=$(sbatch --parsable --array="$tasks" --output="$out.logs/shard-%a.log" \
    --export=ALL "$deploy/slurm-campaign.sh")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --job-name=alv-mc-merge \
    --output="$out.logs/merge.log" --export=ALL \
    --wrap "exec \"\${ALV_PITCH:-alv-pitch}\" merge \"$shards_dir\"/* --out \"$out\"")
echo "array ${array}"
echo "merge ${merge%%;*}"
