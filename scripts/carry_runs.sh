#!/usr/bin/env bash
# Carries the finished runs of a study that outlasts one machine (or one session on it) to the
# next, without their checkpoints:
#   scripts/carry_runs.sh save runs/maze2d-standard docs/results/standard-runs/maze2d
#   scripts/carry_runs.sh restore docs/results/standard-runs/maze2d runs/maze2d-standard
# `save` copies, of every run whose results.json holds both splits, what the study's report
# reads (config.toml, metrics.jsonl, results.json, stages.json, rollouts/) and the manifest of
# the data it was trained on (eval-data/manifest.json). `restore` puts them back under
# STUDY/runs/. `mpdt reproduce` then regenerates the data from the seed, counts a carried run
# as finished only if its settings are the study's and its data manifest lists the same files
# and sha256 sums (otherwise it stops and names the run), and trains only the runs not carried.
# Restore into the STUDY_DIR the runs were saved from: their config.toml records the data's path.
# A carried run has no checkpoint, so it cannot be evaluated again.
set -euo pipefail
usage="usage: carry_runs.sh save STUDY_DIR DEST | restore DEST STUDY_DIR"
mode=${1:?$usage}
from=${2:?$usage}
to=${3:?$usage}
files=(config.toml metrics.jsonl results.json stages.json)

# a run is finished when results.json holds both splits, the rule `mpdt reproduce` applies
finished() {
    python3 -c 'import json, sys; sys.exit(not {"test", "train"} <= json.load(open(sys.argv[1])).keys())' \
        "$1/results.json" 2>/dev/null
}

case $mode in
save)
    [[ -d $from/runs ]] || { echo "carry_runs.sh: $from/runs missing: not a study directory" >&2; exit 1; }
    n=0
    for run in "$from"/runs/*/; do
        run=${run%/}
        finished "$run" || continue
        dest=$to/$(basename "$run")
        mkdir -p "$dest/eval-data"
        for f in "${files[@]}"; do cp "$run/$f" "$dest/$f"; done
        cp "$run/eval-data/manifest.json" "$dest/eval-data/manifest.json"
        if [[ -d $run/rollouts ]]; then
            rm -rf "$dest/rollouts"
            cp -r "$run/rollouts" "$dest/rollouts"
        fi
        n=$((n + 1))
    done
    echo "carried $n finished runs of $from to $to"
    ;;
restore)
    [[ -d $from ]] || { echo "carry_runs.sh: $from missing" >&2; exit 1; }
    n=0
    for run in "$from"/*/; do
        run=${run%/}
        finished "$run" || { echo "carry_runs.sh: $run holds no finished results.json" >&2; exit 1; }
        dest=$to/runs/$(basename "$run")
        if [[ -e $dest/results.json ]]; then
            echo "carry_runs.sh: $dest already has results; left as it is" >&2
            continue
        fi
        mkdir -p "$dest"
        cp -r "$run"/. "$dest/"
        n=$((n + 1))
    done
    echo "restored $n finished runs into $to/runs"
    ;;
*)
    echo "$usage" >&2
    exit 2
    ;;
esac
