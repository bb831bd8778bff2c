#!/usr/bin/env bash
# The pilot behind the `medium` budget (docs/results.md, "The medium budget"): ATLA on push
# at a third of medium's transitions (1110 training episodes, about 28k transitions), split
# three ways between meta iterations and episodes per collection, and the meta step as Adam
# on the Reptile pseudo-gradient (the default) or as plain interpolation with a larger step.
# The base buffer starts with 1000 x (episodes per collection / 20) meta transitions (what
# keeps the inner loop's own-tool share at the paper's) and the running average spans one
# visit of a tool (B x episodes). Every run is adapted the same way (2 episodes per round).
#
#   bash scripts/pilot_medium.sh [OUT]    # default runs/pilot; resumable: trained runs are kept
#
# About 40 minutes on 2 cores (ten runs of about 2.5 minutes, then their evaluation).
set -euo pipefail
out=${1:-runs/pilot}
atla=${ATLA_MS:-.venv/bin/atla-ms}
mkdir -p "$out"

train() {  # name seed iterations episodes [extra options]
  local name=$1 seed=$2 iterations=$3 episodes=$4
  shift 4
  local dir="$out/$name-seed$seed"
  if [[ -f $dir/metrics.csv ]] && [[ $(tail -n 1 "$dir/metrics.csv" | cut -d, -f1) == "$iterations" ]]; then
    return  # trained to the end already
  fi
  if [[ -f $dir/checkpoints/last.pt ]]; then
    "$atla" train --resume "$dir"
    return
  fi
  "$atla" train --task push --method atla --seed "$seed" --run-dir "$dir" \
    --iterations "$iterations" --base-iterations 5 --episodes-per-collect "$episodes" \
    --reptile.base-init-transitions $((1000 * episodes / 20)) --running-average $((5 * episodes)) "$@"
}

for seed in 0 1; do
  train eps2 "$seed" 111 2
  train eps5 "$seed" 44 5
  train eps10 "$seed" 22 10
  train eps2-interp0.1 "$seed" 111 2 --reptile.meta-optimizer sgd --reptile.meta-lr 0.1
  train eps2-interp0.5 "$seed" 111 2 --reptile.meta-optimizer sgd --reptile.meta-lr 0.5
done
# One evaluation of every run (each recorded in $out/eval/runs/RUN); the combined report in $out/eval
# lumps them together as "atla", so the tables come from the summary, by configuration.
"$atla" evaluate "$out"/eps*-seed* --episodes 2 --out "$out/eval"
"${PYTHON:-.venv/bin/python}" scripts/pilot_medium_summary.py "$out" docs/results/pilot_medium_results.csv
