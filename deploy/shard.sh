#!/bin/sh
# One shard of a sharded Monte Carlo campaign: the one command line that both recipes run
# (deploy/slurm-campaign.sh for a Slurm array task, deploy/k8s-campaign.yaml for a
# Kubernetes indexed pod), so that the two cannot drift apart.
#
#   shard.sh INDEX COUNT      INDEX is 0-based (as Slurm and Kubernetes number them);
#                             alv-pitch's shards are numbered 1..COUNT.
#
# The campaign, from the environment (defaults in brackets):
#   ALV_PITCH     the binary [alv-pitch on the PATH]
#   ALV_SCENARIO  the scenario file [none: the defaults]
#   ALV_LAW       csm, dsm or both [both]
#   ALV_RUNS      runs of the whole campaign [100000]
#   ALV_SEED      the seed [2026]
#   ALV_THREADS   threads of this shard [0: one per core]
#   ALV_SHARDS_DIR  where shard k is written, as ALV_SHARDS_DIR/k [shards]
set -eu
if [ "$#" -ne 2 ]; then
    echo "usage: shard.sh INDEX COUNT (INDEX 0-based)" >&2
    exit 2
fi
k=$(($1 + 1))
n=$2
set -- monte-carlo --law "${ALV_LAW:-both}" --runs "${ALV_RUNS:-100000}" --seed "${ALV_SEED:-2026}" \
    --threads "${ALV_THREADS:-0}" --shard "$k/$n" --out "${ALV_SHARDS_DIR:-shards}/$k"
if [ -n "${ALV_SCENARIO:-}" ]; then
    set -- --scenario "$ALV_SCENARIO" "$@"
fi
exec "${ALV_PITCH:-alv-pitch}" "$@"
