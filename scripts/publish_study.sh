#!/usr/bin/env bash
# Copies a finished study's report into docs/results under one name:
#   scripts/publish_study.sh runs/ml1-reach-quick ml1-reach-quick
# writes docs/results/NAME.md (its figure links renamed), NAME.json (results.json),
# NAME-study.json (study.json), NAME-curves.{png,svg} and its rollout GIFs as NAME-rollouts/.
set -euo pipefail
study=${1:?usage: publish_study.sh STUDY_DIR NAME}
name=${2:?usage: publish_study.sh STUDY_DIR NAME}
out=$(cd "$(dirname "$0")/.." && pwd)/docs/results
for f in report.md results.json study.json; do
    [[ -f "$study/$f" ]] || { echo "publish_study.sh: $study/$f missing: is the study finished?" >&2; exit 1; }
done
# the figure's stem as the study recorded it (learning_curves, or an ablation's own)
stem=$(sed -n 's/.*"curves": *"\([^"]*\)".*/\1/p' "$study/study.json")
[[ -n "$stem" ]] || { echo "publish_study.sh: $study/study.json names no curves figure" >&2; exit 1; }
cp "$study/results.json" "$out/$name.json"
cp "$study/study.json" "$out/$name-study.json"
cp "$study/$stem.png" "$out/$name-curves.png"
cp "$study/$stem.svg" "$out/$name-curves.svg"
if compgen -G "$study/rollouts/*.gif" > /dev/null; then
    mkdir -p "$out/$name-rollouts"
    cp "$study"/rollouts/*.gif "$out/$name-rollouts/"
fi
sed "s/($stem\.png)/($name-curves.png)/; s/($stem\.svg)/($name-curves.svg)/; s/(rollouts\//($name-rollouts\//" \
    "$study/report.md" > "$out/$name.md"
echo "published $study as docs/results/$name.{md,json} with its curves"
