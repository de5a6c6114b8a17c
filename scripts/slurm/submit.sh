#!/usr/bin/env bash
# Submits an mpdt study to Slurm as three dependent jobs: the data, an array over the training
# runs, and the report.
#
#   scripts/slurm/submit.sh [--shards N] [--sbatch-args "..."] -- REPRODUCE_ARGS...
#
# REPRODUCE_ARGS are those of `mpdt reproduce` (--env, --preset, --seeds, --methods, --out, ...);
# --out must be on a filesystem every node sees. N defaults to the number of runs (one array
# task per run). MPDT names the binary (default: `mpdt` on PATH). Prints the three job ids.
# Re-submitting the same study is safe: finished jobs are skipped, a run in progress elsewhere
# is refused by its lock.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
shards=""
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --shards) shards=$2; shift 2 ;;
        --sbatch-args) read -r -a extra <<< "$2"; shift 2 ;;
        --) shift; break ;;
        *) echo "submit.sh: unknown option '$1' (REPRODUCE_ARGS go after --)" >&2; exit 2 ;;
    esac
done
MPDT=${MPDT:-$(command -v mpdt || true)}
if [[ -z "$MPDT" || ! -x "$MPDT" ]]; then
    echo "submit.sh: no mpdt binary: set MPDT=/path/to/mpdt or put mpdt on PATH" >&2
    exit 2
fi
export MPDT

plan=$("$MPDT" reproduce "$@" --plan)
field() { sed -n "s/.*\"id\":\"\([^\"]*\)\",\"kind\":\"$1\".*/\1/p" <<< "$plan"; }
data_id=$(field data)
report_id=$(field report)
runs=$(grep -c '"kind":"run"' <<< "$plan")
out=$(sed -n 's/.*"kind":"report".*"dir":"\([^"]*\)".*/\1/p' <<< "$plan")
shards=${shards:-$runs}
(( shards > runs )) && shards=$runs
logs="$out/slurm"
mkdir -p "$logs"

sub() { sbatch --parsable "${extra[@]}" "$@" | cut -d';' -f1; }
data_job=$(sub --job-name=mpdt-data --output="$logs/%x-%j.out" \
    "$here/study.sbatch" "$@" --only "$data_id")
runs_job=$(sub --job-name=mpdt-runs --output="$logs/%x-%A_%a.out" \
    --dependency="afterok:$data_job" --kill-on-invalid-dep=yes --array="1-$shards" \
    "$here/study.sbatch" "$@")
report_job=$(sub --job-name=mpdt-report --output="$logs/%x-%j.out" \
    --dependency="afterok:$runs_job" --kill-on-invalid-dep=yes \
    "$here/study.sbatch" "$@" --only "$report_id")
echo "data $data_job runs $runs_job ($runs runs in $shards shards) report $report_job; logs in $logs"
