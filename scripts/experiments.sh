#!/usr/bin/env bash
# The experiments behind docs/results.md's answers to the paper's questions, in the order
# they are worth running: each is an `atla-ms experiment`, resumable (a trained run is read
# back, an interrupted one continues from its last checkpoint), so this script may be
# stopped with Ctrl-C and started again in a later session. A step whose page already keeps
# some runs (docs/results/NAME/experiment.json, written with results.csv) carries them, even
# on a machine without their run folders, and trains only the rest. When one finishes, its results
# CSV goes to docs/results/NAME/results.csv and `atla-ms report tables` writes that folder's
# page (report.md, tables, curves); a hand-written notes.md there is kept and shown on it.
# Every step that made a published page adapted with the paper's Alg. 2 update rule (recipe
# alg2, which was also the default until the default's actor began to wait out round 1:
# docs/results/findings.md, section 8), except the steps that name `default`: lift-medium,
# push-large, push-paper and the later adaptation screens.
#
#   bash scripts/experiments.sh [STEP...]   # default: all steps, in order
#   bash scripts/experiments.sh pages       # remake every page under docs/results/ from its CSV
#   MAX_NEW_RUNS=3 bash scripts/experiments.sh push-large   # a sitting: 3 more runs, then publish
#
# Steps (wall time on 2 cores, measured or, where marked ~, estimated):
#   push-medium    push, medium budget: atla, at, sac-la, sac, at-tinyla, at-xl x 3 seeds (2.2 h)
#   sweep-medium   sweep, medium budget: the 4 methods x 3 seeds (2.1 h)
#   lift-quick     lift, quick budget: the 4 methods x 3 seeds (26 min)
#   lift-medium    lift, medium budget: the 4 methods x 3 seeds, the default adaptation (the
#                  paper's rounds) (~3 h on a quiet machine: about 8 min of training and 6 min of
#                  evaluation per run, measured)
#   lift-medium-alg2  lift-medium's runs adapted again with Alg. 2 as written (~1.2 h)
#   lift-medium-one-description  lift-medium's SAC-LA runs adapted again with the default, each
#                  test tool reading its first description alone (--descriptions 1), against
#                  one drawn per episode (~20 min)
#   push-large     push, large budget (1/10 of the paper's transitions): the 4 methods x 3 seeds,
#                  the default adaptation with the paper's rounds (~8 h: ~30 min of training and
#                  ~8 min of evaluation per run)
#   push-large-alg2  the push-large runs whose folders are on this machine, and which no earlier
#                  sitting adapted, adapted again with Alg. 2 as written (issue 30 asks for both);
#                  each sitting's runs keep a CSV of their own under the page's sittings/, which
#                  the page is made from (~6 min a run)
#   push-large-last  push-large's ATLA runs, whose best.pt came at 31-70% of the budget, adapted
#                  from their last.pt with the default (~25 min)
#   push-paper     push, the paper's budget: ATLA and SAC, one seed each (~10 h: ~5 h a run)
#   push-budgets   no training: the pages of push's scores and the questions' P(X > Y) against
#                  the budget, from the published pages of quick, medium and, once they are
#                  in, large and paper: adapted with the default (docs/results/push_budgets)
#                  and with Alg. 2 as written (push_budgets_alg2; seconds)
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
#   push-medium-paper-rounds  push-medium's four paper methods adapted again with Alg. 2's
#                  update rule (the default then) and the paper's rounds, 20 episodes x 10 (~1.7 h)
#   push-medium-two-episode-rounds  the same runs adapted with Alg. 2's 2-episode rounds (~25 min)
#   push-medium-two-episode-100-rounds  push-medium's ATLA runs adapted with the paper's data
#                  (5,000 transitions a tool) in 100 rounds of 2 episodes: round size against total
#                  data, beside the two steps above (27 min)
#   push-medium-first-round-dip  push-medium's runs, two rounds of 20 episodes with the actor
#                  frozen (every method), the encoder frozen and a third of the learning rate
#                  (ATLA, SAC-LA): is the drop after round 1 the updates or round 2's starts?
#                  (findings section 6; CSVs in docs/results/push_medium_first_round_dip; 35 min)
#   push-medium-paper-rounds-lr  push-medium's ATLA runs adapted with the paper's rounds at a
#                  learning rate of 1e-4 (27 min)
#   push-medium-paper-rounds-critic-first  push-medium's four paper methods adapted with the
#                  paper's rounds, the actor head waiting out the first round while the critic
#                  refits to the new tool (1000 transitions: the actor learns once round 2 is in;
#                  ~1.7 h)
#   sweep-medium-paper-rounds  the same as push-medium-paper-rounds for sweep-medium's ATLA and
#                  AT runs (~1.5 h)
#   sweep-medium-paper-rounds-default  the same runs and rounds with the default adaptation (~1.5 h)
#   sweep-medium-critic-first-2  the same with the actor waiting out two rounds (~1.2 h)
#   sweep-medium-actor-warmup  sweep-medium's ATLA runs, the default with the actor's learning
#                  rate warmed up over its first 3 rounds (~25 min)
#   push-medium-conservative-critic  ATLA trained at medium again, adapted with the default, with
#                  the default plus a conservative (CQL) critic, W = 1, and with that and the
#                  encoder held (1.4 h quiet: 18 min a run, then 9 min an adaptation)
set -euo pipefail
atla=${ATLA_MS:-.venv/bin/atla-ms}
all=(push-medium sweep-medium lift-quick lift-medium lift-medium-alg2 lift-medium-one-description push-large push-large-alg2 push-large-last push-paper push-budgets hammer-quick push-ablations push-description-edits sac-la-random
  sac-la-random-matched push-rgb-quick push-quick-state-50hz push-medium-warmup push-medium-critic-first
  push-medium-critic-anchor push-medium-paper-rounds push-medium-two-episode-rounds push-medium-two-episode-100-rounds
  push-medium-first-round-dip push-medium-paper-rounds-lr push-medium-paper-rounds-critic-first
  sweep-medium-paper-rounds sweep-medium-paper-rounds-default sweep-medium-critic-first-2
  sweep-medium-actor-warmup push-medium-conservative-critic)
steps=("${@:-${all[@]}}")

publish() {  # folder under docs/results, task or "-", title, [the run's report folder to copy from]
  local folder="docs/results/$1" task=$2 title=$3
  if [[ -n ${4:-} ]]; then
    mkdir -p "$folder"
    cp "$4/results.csv" "$folder/results.csv"
    if [[ -f $4/experiment.json ]]; then cp "$4/experiment.json" "$folder/experiment.json"; fi
  fi
  local task_option=()
  [[ $task != - ]] && task_option=(--task "$task")
  "$atla" report tables "$folder/results.csv" --out "$folder" --title "$title" --allow-incomplete \
    ${task_option[@]+"${task_option[@]}"} > /dev/null
}

experiment() {  # name task page-task ("-": no paper rows) title [atla-ms experiment options]
  local name=$1 task=$2 page_task=$3 title=$4
  shift 4
  local out="runs/experiments/$name" page="docs/results/${name//-/_}"
  if [[ -f $page/experiment.json && ! -f $out/experiment.json ]]; then  # runs published by an earlier session
    mkdir -p "$out"
    cp "$page/results.csv" "$page/experiment.json" "$out/"
  fi
  "$atla" experiment --out "$out" --task "$task" ${MAX_NEW_RUNS:+--max-new-runs "$MAX_NEW_RUNS"} "$@"
  publish "${name//-/_}" "$page_task" "$title" "$out"
}

#: Every page under docs/results/: folder, task ("-": no paper rows), title.
pages=(
  "push_medium push Push at medium: six methods"
  "sweep_medium sweep Sweep at medium: the paper's four methods"
  "lift_quick lift Lift at quick"
  "lift_medium lift Lift at medium"
  "lift_medium_alg2 lift Lift at medium, adapted with Alg. 2 as written"
  "lift_medium_one_description lift Lift at medium: SAC-LA adapted with one description per tool"
  "hammer_quick hammer Hammer at quick"
  "push_rgb_quick push Push with rgb observations at quick"
  "push_quick_state_50hz push Push at quick, state, on push-rgb-quick's settings"
  "push_quick push Push at quick (100 Hz physics)"
  "push_quick_eval push Push at quick: the evaluation protocol's first runs"
  "push_quick_all push Push at quick: the first cut's protocol"
  "push_quick_draw1 push Push at quick: another draw of evaluation starts"
  "sweep_quick sweep Sweep at quick: the first cut's protocol"
  "pilot_medium - The medium budget's pilot"
  "push_medium_atla_rerun push Push at medium: ATLA trained again"
  "push_medium_no_meta_buffer - Push at medium: ATLA without the meta buffer"
  "push_medium_random_language_matched - Push at medium: ATLA with matched random language"
  "push_medium_sac_la_random_language - Push at medium: SAC-LA with random language"
  "push_medium_sac_la_random_language_matched - Push at medium: SAC-LA with matched random language"
  "push_medium_adapted_crowbar_single_sentence - Push at medium: the crowbar edit while adapting"
  "push_medium_adapted_trowel_no_handle - Push at medium: the trowel edit while adapting"
  "push_medium_warmup push Push at medium, Alg. 2 with a 200-transition warm-up"
  "push_medium_critic_first push Push at medium, Alg. 2 with the critic first"
  "push_medium_critic_anchor_10 push Push at medium, Alg. 2 with a critic anchor, W = 10"
  "push_medium_critic_anchor_100 push Push at medium, Alg. 2 with a critic anchor, W = 100"
  "push_medium_paper_rounds push Push at medium, adapted with the paper's 20-episode rounds"
  "push_medium_two_episode_rounds push Push at medium, the same runs adapted with 2-episode rounds"
  "push_medium_two_episode_100_rounds push Push at medium, ATLA adapted with the paper's data in 2-episode rounds"
  "push_medium_paper_rounds_lr push Push at medium, ATLA adapted with the paper's rounds at learning rate 1e-4"
  "push_medium_paper_rounds_critic_first push Push at medium, adapted with the paper's rounds, the critic first"
  "sweep_medium_paper_rounds sweep Sweep at medium, adapted with the paper's 20-episode rounds"
  "sweep_medium_paper_rounds_default sweep Sweep at medium, the paper's rounds, the default adaptation"
  "sweep_medium_actor_warmup sweep Sweep at medium, ATLA, the default with the actor's learning rate warmed up"
  "push_medium_atla push Push at medium, ATLA trained again, the default adaptation"
  "push_medium_conservative_critic push Push at medium, ATLA, the default with a conservative critic, W = 1"
  "push_medium_conservative_critic_frozen_encoder push Push at medium, ATLA, the default with a conservative critic, W = 1, the encoder held"
  "push_large push Push at large: the paper's four methods"
  "push_large_last push Push at large: ATLA adapted from its last checkpoint"
  "push_large_alg2 push Push at large, adapted with Alg. 2 as written"
)

for step in "${steps[@]}"; do
  case $step in
    push-medium)
      experiment push-medium push push "Push at medium: six methods" --budget medium \
        --methods atla,at,sac-la,sac,at-tinyla,at-xl --adapt-episodes 2 alg2 ;;
    sweep-medium)
      experiment sweep-medium sweep sweep "Sweep at medium: the paper's four methods" --budget medium --adapt-episodes 2 alg2 ;;
    lift-quick)
      experiment lift-quick lift lift "Lift at quick" --budget quick alg2 ;;
    lift-medium)
      experiment lift-medium lift lift "Lift at medium" --budget medium default ;;
    lift-medium-alg2)  # the same runs adapted with the paper's Alg. 2 as written (issue 30 asks for both)
      "$atla" evaluate runs/experiments/lift-medium/runs/*-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/lift-medium/alg2 alg2
      publish lift_medium_alg2 lift "Lift at medium, adapted with Alg. 2 as written" runs/experiments/lift-medium/alg2 ;;
    lift-medium-one-description)  # does a new description each episode keep SAC-LA from learning the lift?
      "$atla" evaluate runs/experiments/lift-medium/runs/sac-la-seed? --descriptions 1 --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/lift-medium/one-description default
      publish lift_medium_one_description lift "Lift at medium: SAC-LA adapted with one description per tool" \
        runs/experiments/lift-medium/one-description ;;
    push-large)
      experiment push-large push push "Push at large: the paper's four methods" --budget large default ;;
    push-large-alg2)  # run in the sitting that trained the runs: their folders do not outlive it
      shopt -s nullglob
      mkdir -p docs/results/push_large_alg2/sittings
      done_runs=$(basename -a docs/results/push_large_alg2/sittings/*.csv 2>/dev/null | sed 's/\.csv$//' | tr + '\n')
      large=()
      for run in runs/experiments/push-large/runs/*-seed?; do  # evaluated by push-large, and not adapted by Alg. 2 yet
        if [[ -f $run/eval.json ]] && ! grep -qx "$(basename "$run")" <<< "$done_runs"; then large+=("$run"); fi
      done
      if [[ ${#large[@]} == 0 ]]; then echo "no push-large run folder here that Alg. 2 has not adapted: run push-large first" >&2; exit 1; fi
      names=$(basename -a "${large[@]}" | paste -sd+)
      "$atla" evaluate "${large[@]}" --iterations 10 --episodes 20 --eval-episodes 40 --eval-every 5 \
        --out runs/experiments/push-large/alg2 alg2
      cp runs/experiments/push-large/alg2/results.csv "docs/results/push_large_alg2/sittings/$names.csv"
      "$atla" report tables docs/results/push_large_alg2/sittings/*.csv --out docs/results/push_large_alg2 \
        --title "Push at large, adapted with Alg. 2 as written" --task push --allow-incomplete > /dev/null ;;
    push-large-last)  # the last checkpoint where the best one came early: ATLA alone (AT's, SAC-LA's and SAC's came at 81-99%)
      "$atla" evaluate runs/experiments/push-large/runs/atla-seed? --checkpoint last --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-large/last default
      publish push_large_last push "Push at large: ATLA adapted from its last checkpoint" runs/experiments/push-large/last
      others=$(mktemp --suffix .csv)  # push-large's other three methods, from best.pt as published
      awk -F, 'NR == 1 || $1 != "atla"' docs/results/push_large/results.csv > "$others"
      "$atla" report tables docs/results/push_large_last/results.csv "$others" --task push \
        --out docs/results/push_large_last/beside_the_others \
        --title "Push at large: ATLA from last.pt beside AT, SAC-LA and SAC from best.pt" > /dev/null
      rm "$others" ;;
    push-paper)
      experiment push-paper push push "Push at the paper's budget: ATLA and SAC" --budget paper --methods atla,sac \
        --seeds 1 default ;;
    push-budgets)  # each budget's page where it has been published, once adapted with the default, once with Alg. 2
      quick=docs/results/push_quick_eval  # Alg. 2 in 2-episode rounds, on both pages: `quick` keeps its small rounds
      with_default=(quick=$quick medium=docs/results/push_medium_paper_rounds_critic_first)
      with_alg2=(quick=$quick medium=docs/results/push_medium_paper_rounds)
      [[ -f docs/results/push_large/results.csv ]] && with_default+=(large=docs/results/push_large)
      [[ -f docs/results/push_large_alg2/results.csv ]] && with_alg2+=(large=docs/results/push_large_alg2)
      [[ -f docs/results/push_paper/results.csv ]] && with_default+=(paper=docs/results/push_paper)
      "$atla" report budgets "${with_default[@]}" --task push --out docs/results/push_budgets \
        --title "Push against the training budget, adapted with the default" > /dev/null
      "$atla" report budgets "${with_alg2[@]}" --task push --out docs/results/push_budgets_alg2 \
        --title "Push against the training budget, adapted with Alg. 2 as written" > /dev/null ;;
    hammer-quick)
      experiment hammer-quick hammer hammer "Hammer at quick" --budget quick alg2 ;;
    push-ablations)
      experiment push-medium-random-language-matched push - "Push at medium: ATLA with matched random language" \
        --budget medium --methods atla --ablation random-language-matched --adapt-episodes 2 alg2
      experiment push-medium-no-meta-buffer push - "Push at medium: ATLA without the meta buffer" \
        --budget medium --methods atla --ablation no-meta-buffer --adapt-episodes 2 alg2 ;;
    push-description-edits)  # the experiment's protocol, on the edited tool only
      for edit in crowbar-single-sentence trowel-no-handle; do
        "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --tools "${edit%%-*}" --iterations 10 \
          --episodes 2 --eval-episodes 40 --eval-every 5 --description-ablation "$edit" \
          --out "runs/experiments/push-medium-adapted-$edit" alg2
        publish "push_medium_adapted_${edit//-/_}" - "Push at medium: the $edit edit while adapting" \
          "runs/experiments/push-medium-adapted-$edit"
      done ;;
    sac-la-random)
      experiment push-medium-sac-la-random-language push - "Push at medium: SAC-LA with random language" \
        --budget medium --methods sac-la --ablation random-language --adapt-episodes 2 alg2 ;;
    sac-la-random-matched)
      experiment push-medium-sac-la-random-language-matched push - "Push at medium: SAC-LA with matched random language" \
        --budget medium --methods sac-la --ablation random-language-matched --adapt-episodes 2 alg2 ;;
    push-rgb-quick)
      experiment push-rgb-quick push push "Push with rgb observations at quick" --budget quick --obs rgb alg2 ;;
    push-quick-state-50hz)
      experiment push-quick-state-50hz push push "Push at quick, state, on push-rgb-quick's settings" --budget quick \
        --methods atla,at alg2 ;;
    push-medium-paper-rounds)  # Alg. 2's update rule (the default then) with the paper's rounds: 20 episodes x 10
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,at,sac-la,sac}-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium/paper-budget alg2
      publish push_medium_paper_rounds push "Push at medium, adapted with the paper's 20-episode rounds" \
        runs/experiments/push-medium/paper-budget ;;
    push-medium-two-episode-rounds)  # the same runs with Alg. 2's 2-episode rounds, beside the step above
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,at,sac-la,sac}-seed? --iterations 10 --episodes 2 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium/two-episode-rounds alg2
      publish push_medium_two_episode_rounds push "Push at medium, the same runs adapted with 2-episode rounds" \
        runs/experiments/push-medium/two-episode-rounds ;;
    push-medium-two-episode-100-rounds)  # as many transitions as the paper's rounds, in rounds of 2 episodes
      "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 100 --episodes 2 \
        --eval-episodes 40 --eval-every 50 --out runs/experiments/push-medium/two-episode-100-rounds alg2
      publish push_medium_two_episode_100_rounds push \
        "Push at medium, ATLA adapted with the paper's data in 2-episode rounds" \
        runs/experiments/push-medium/two-episode-100-rounds ;;
    push-medium-first-round-dip)  # exploration returns of rounds 1 and 2 only (no evaluation episodes)
      two_rounds=(--iterations 2 --episodes 20 --eval-episodes 0)
      dip=docs/results/push_medium_first_round_dip
      mkdir -p "$dip"
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,at,sac-la,sac}-seed? "${two_rounds[@]}" \
        --out runs/experiments/push-medium/frozen-actor-two-rounds alg2 --learn critic
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,sac-la}-seed? "${two_rounds[@]}" \
        --out runs/experiments/push-medium/freeze-encoder-two-rounds alg2 --freeze-encoder
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,sac-la}-seed? "${two_rounds[@]}" \
        --out runs/experiments/push-medium/lr1e-4-two-rounds alg2 --lr 1e-4
      for variant in frozen-actor freeze-encoder lr1e-4; do
        cp "runs/experiments/push-medium/$variant-two-rounds/results.csv" "$dip/$variant.csv"
      done ;;
    push-medium-paper-rounds-lr)
      "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium/paper-rounds-lr1e-4 alg2 --lr 1e-4
      publish push_medium_paper_rounds_lr push "Push at medium, ATLA adapted with the paper's rounds at learning rate 1e-4" \
        runs/experiments/push-medium/paper-rounds-lr1e-4 ;;
    push-medium-paper-rounds-critic-first)
      "$atla" evaluate runs/experiments/push-medium/runs/{atla,sac-la,at,sac}-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium/paper-rounds-critic-first alg2 \
        --critic-first-transitions 1000  # what the default's critic_first_rounds = 1 does, as first run
      publish push_medium_paper_rounds_critic_first push "Push at medium, adapted with the paper's rounds, the critic first" \
        runs/experiments/push-medium/paper-rounds-critic-first ;;
    sweep-medium-paper-rounds)
      "$atla" evaluate runs/experiments/sweep-medium/runs/{atla,at}-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/sweep-medium/paper-budget alg2
      publish sweep_medium_paper_rounds sweep "Sweep at medium, adapted with the paper's 20-episode rounds" \
        runs/experiments/sweep-medium/paper-budget ;;
    sweep-medium-paper-rounds-default)
      "$atla" evaluate runs/experiments/sweep-medium/runs/{atla,at}-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/sweep-medium/paper-rounds-default default
      publish sweep_medium_paper_rounds_default sweep "Sweep at medium, the paper's rounds, the default adaptation" \
        runs/experiments/sweep-medium/paper-rounds-default ;;
    sweep-medium-critic-first-2)
      "$atla" evaluate runs/experiments/sweep-medium/runs/{atla,at}-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/sweep-medium/critic-first-2 default --critic-first-rounds 2
      publish sweep_medium_critic_first_2 sweep "Sweep at medium, the paper's rounds, the actor waiting out two rounds" \
        runs/experiments/sweep-medium/critic-first-2 ;;
    sweep-medium-actor-warmup)
      "$atla" evaluate runs/experiments/sweep-medium/runs/atla-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/sweep-medium/actor-warmup default --actor-warmup-rounds 3
      publish sweep_medium_actor_warmup sweep "Sweep at medium, ATLA, the default with the actor's learning rate warmed up" \
        runs/experiments/sweep-medium/actor-warmup ;;
    push-medium-conservative-critic)  # its own ATLA runs: push-medium's 18 take 2.2 h to remake
      experiment push-medium-atla push push "Push at medium, ATLA trained again, the default adaptation" \
        --budget medium --methods atla default
      "$atla" evaluate runs/experiments/push-medium-atla/runs/atla-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-atla/conservative-critic-1 default \
        --conservative-critic 1
      publish push_medium_conservative_critic push "Push at medium, ATLA, the default with a conservative critic, W = 1" \
        runs/experiments/push-medium-atla/conservative-critic-1
      "$atla" evaluate runs/experiments/push-medium-atla/runs/atla-seed? --iterations 10 --episodes 20 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-atla/conservative-critic-1-frozen-encoder \
        default --conservative-critic 1 --freeze-encoder
      publish push_medium_conservative_critic_frozen_encoder push \
        "Push at medium, ATLA, the default with a conservative critic, W = 1, the encoder held" \
        runs/experiments/push-medium-atla/conservative-critic-1-frozen-encoder ;;
    push-medium-warmup)  # the experiment's protocol (K = 40 at 0, 5, 10) plus the warm-up
      "$atla" evaluate runs/experiments/push-medium/runs/*-seed? --iterations 10 --episodes 2 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-warmup alg2 --warmup-transitions 200
      publish push_medium_warmup push "Push at medium, Alg. 2 with a 200-transition warm-up" \
        runs/experiments/push-medium-warmup ;;
    push-medium-critic-first)
      "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 10 --episodes 2 \
        --eval-episodes 40 --eval-every 5 --out runs/experiments/push-medium-critic-first alg2 --critic-first-transitions 200
      publish push_medium_critic_first push "Push at medium, Alg. 2 with the critic first" \
        runs/experiments/push-medium-critic-first ;;
    push-medium-critic-anchor)
      for weight in 10 100; do
        "$atla" evaluate runs/experiments/push-medium/runs/atla-seed? --iterations 10 --episodes 2 \
          --eval-episodes 40 --eval-every 5 --out "runs/experiments/push-medium-critic-anchor-$weight" alg2 --critic-anchor "$weight"
        publish "push_medium_critic_anchor_$weight" push "Push at medium, Alg. 2 with a critic anchor, W = $weight" \
          "runs/experiments/push-medium-critic-anchor-$weight"
      done ;;
    pages)
      for page in "${pages[@]}"; do
        read -r folder task title <<< "$page"
        echo "[pages] $folder"
        publish "$folder" "$task" "$title"
      done ;;
    *)
      echo "unknown step '$step': choose from ${all[*]} pages" >&2
      exit 2 ;;
  esac
done
