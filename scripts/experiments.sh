#!/usr/bin/env bash
# The experiments behind docs/results.md's answers to the paper's questions, in the order
# they are worth running: each is an `atla-ms experiment`, resumable (a trained run is read
# back, an interrupted one continues from its last checkpoint), so this script may be
# stopped with Ctrl-C and started again in a later session. When one finishes, its results
# CSV and questions table are copied under docs/results/ (the tables in docs/results.md are
# remade from those with `atla-ms report FILE.csv --task TASK`).
#
#   bash scripts/experiments.sh [STEP...]   # default: all steps, in order
#
# Steps (wall time on 2 cores, measured or, where marked ~, estimated):
#   push-medium    push, medium budget: atla, at, sac-la, sac, at-tinyla, at-xl x 3 seeds (2.2 h)
#   sweep-medium   sweep, medium budget: the 4 methods x 3 seeds (2.1 h)
#   lift-quick     lift, quick budget: the 4 methods x 3 seeds (26 min)
#   lift-medium    lift, medium budget: the 4 methods x 3 seeds (~4.3 h: about 15 min of training
#                  and 6 min of evaluation per run, lift's grasping physics being slower than push's)
#   hammer-quick   hammer, quick budget: the 4 methods x 3 seeds (44 min)
#   push-ablations push, medium budget: ATLA trained with each of 2 ablations x 3 seeds: the
#                  matched random language, no meta buffer (23 min and 55 min)
#   push-description-edits  the paper's two description edits (Fig. 5) applied to the ATLA runs
#                  of push-medium while they adapt, on the edited tool: the same weights with
#                  and without the edit, paired (the edits touch test tools only, which
#                  meta-training never reads; 6 min)
#   sac-la-random  push, medium budget: SAC-LA with random language x 3 seeds, against SAC-LA
#                  of push-medium: does the description's meaning or the extra input slow
#                  SAC down? (18 min)
#   sac-la-random-matched  as sac-la-random, with the random vectors rescaled to the
#                  descriptions' per-dimension mean and spread (the plain random vectors
#                  are about 7 times their magnitude), so only the meaning differs (19 min)
#   push-rgb-quick push with rgb observations (the paper's setting), quick budget: the 4
#                  methods x 3 seeds (about 3.2 h: 16 min per run, 10 of them adapting and
#                  evaluating, measured on a quiet machine)
#   push-quick-state-50hz  push-rgb-quick's settings with state observations, ATLA and AT
#                  x 3 seeds: what pixels cost, paired by (tool, seed) (20 min)
#   push-medium-warmup  the push-medium runs adapted again with no update before 200
#                  transitions (the Alg. 2 variant that helped ATLA at quick): does waiting
#                  stop adaptation unlearning for every method? (35 min)
#   push-medium-critic-first  push-medium's ATLA runs adapted again with the actor head waiting
#                  for 200 transitions while the critic refits (12 min)
#   push-medium-critic-anchor  push-medium's ATLA runs adapted again with the critic side
#                  pulled towards its trained weights, W = 10 and W = 100 (12 min each, quiet)
set -euo pipefail
atla=${ATLA_MS:-.venv/bin/atla-ms}
all=(push-medium sweep-medium lift-quick lift-medium hammer-quick push-ablations push-description-edits sac-la-random
  sac-la-random-matched push-rgb-quick push-quick-state-50hz push-medium-warmup push-medium-critic-first
  push-medium-critic-anchor)
steps=("${@:-${all[@]}}")

experiment() {  # name [atla-ms experiment options]
  local name=$1
  shift
  local out="runs/experiments/$name"
  "$atla" experiment --out "$out" "$@"
  cp "$out/results.csv" "docs/results/${name//-/_}_results.csv"
  if [[ -f $out/questions.md ]]; then
    cp "$out/questions.md" "docs/results/${name//-/_}_questions.md"
  fi
}

for step in "${steps[@]}"; do
  case $step in
    push-medium)
      experiment push-medium --task push --budget medium --methods atla,at,sac-la,sac,at-tinyla,at-xl ;;
    sweep-medium)
      experiment sweep-medium --task sweep --budget medium ;;
    lift-quick)
      experiment lift-quick --task lift --budget quick ;;
    lift-medium)
      experiment lift-medium --task lift --budget medium ;;
    hammer-quick)
      experiment hammer-quick --task hammer --budget quick ;;
    push-ablations)
      for ablation in random-language-matched no-meta-buffer; do
        experiment "push-medium-$ablation" --task push --budget medium --methods atla --ablation "$ablation"
      done ;;
    push-description-edits)  # the experiment's protocol, on the edited tool only
      for edit in crowbar-single-sentence trowel-no-handle; do
        "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --tools "${edit%%-*}" --iterations 10 \
          --episodes 2 --eval-episodes 40 --eval-every 5 --description-ablation "$edit" \
          --out "runs/experiments/push-medium-adapted-$edit"
        cp "runs/experiments/push-medium-adapted-$edit/results.csv" "docs/results/push_medium_adapted_${edit//-/_}_results.csv"
      done ;;
    sac-la-random)
      experiment push-medium-sac-la-random-language --task push --budget medium --methods sac-la --ablation random-language ;;
    sac-la-random-matched)
      experiment push-medium-sac-la-random-language-matched --task push --budget medium --methods sac-la \
        --ablation random-language-matched ;;
    push-rgb-quick)
      experiment push-rgb-quick --task push --budget quick --obs rgb ;;
    push-quick-state-50hz)
      experiment push-quick-state-50hz --task push --budget quick --methods atla,at ;;
    push-medium-warmup)  # the experiment's protocol (K = 40 at 0, 5, 10) plus the warm-up
      "$atla" evaluate runs/experiments/push-medium/runs/*-seed? --iterations 10 --episodes 2 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-warmup alg2 --warmup-transitions 200
      cp runs/experiments/push-medium-warmup/results.csv docs/results/push_medium_warmup_results.csv ;;
    push-medium-critic-first)
      "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 10 --episodes 2 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-critic-first alg2 --critic-first-transitions 200
      cp runs/experiments/push-medium-critic-first/results.csv docs/results/push_medium_critic_first_results.csv ;;
    push-medium-critic-anchor)
      for weight in 10 100; do
        "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 10 --episodes 2 \
          --eval-episodes 40 --eval-every 5 --out "runs/experiments/push-medium-critic-anchor-$weight" alg2 --critic-anchor "$weight"
        cp "runs/experiments/push-medium-critic-anchor-$weight/results.csv" \
          "docs/results/push_medium_critic_anchor_${weight}_results.csv"
      done ;;
    *)
      echo "unknown step '$step': choose from ${all[*]}" >&2
      exit 2 ;;
  esac
done
