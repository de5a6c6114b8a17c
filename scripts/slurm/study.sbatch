#!/usr/bin/env bash
# One job of an mpdt study on Slurm: `sbatch study.sbatch REPRODUCE_ARGS...` runs
# `mpdt reproduce REPRODUCE_ARGS...`; as an array task it adds `--shard K/N` from the array, so
# `--array=1-N` trains the study's runs in N parts. submit.sh submits the data job, the array
# and the report job with their dependencies; see docs/cluster.md.
#
# The resources below are a starting point for one DT run at a time; edit them for your site.
#SBATCH --job-name=mpdt
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=24:00:00
set -euo pipefail

MPDT=${MPDT:-mpdt}
args=("$@")
if [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    args+=(--shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}")
fi
# rayon's pool follows the allocation, not the node's core count.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-${RAYON_NUM_THREADS:-2}}
echo "mpdt study job ${SLURM_JOB_ID:-?} on $(hostname): ${MPDT} reproduce ${args[*]}"
exec "$MPDT" reproduce "${args[@]}"
