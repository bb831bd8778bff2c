"""How far two adaptation rounds move a trained policy's deterministic actions on a new tool,
under several adaptation options: whether the first actor updates' move is bound by the
step size (then a smaller or warmed-up learning rate shortens it) or by where the critic
points (then it does not). The states are those the trained policy visits on 6 starts of the
tool; each option adapts from the same trained weights (docs/results/findings.md, section 9).

    python scripts/actor_move.py runs/experiments/sweep-medium/runs/atla-seed0 hammer,crowbar,spoon
"""

from __future__ import annotations

import sys

import numpy as np

from atla_ms.errors import EvaluationError
from atla_ms.eval.evaluation import open_trained_run
from atla_ms.eval.video import adapt_here
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.local_adaptation import sac_from_state
from atla_ms.learners.rollout import make_collection_env, obs_arrays
from atla_ms.tasks.episode import run_episode
from atla_ms.tools import ToolError, get_tool

OPTIONS = {
    "the default (the actor learns from round 2)": AdaptationOptions(),
    "the actor's learning rate warmed up over 3 rounds": AdaptationOptions(actor_warmup_rounds=3),
    "learning rate 3e-5 (a tenth), every network": AdaptationOptions(lr=3e-5),
    "the actor waiting out both rounds": AdaptationOptions(critic_first_rounds=2),
}
ROUNDS, STARTS = 2, range(100, 106)


def visited_frames(run, sac, tool: str, language: int) -> list:
    env = make_collection_env(run.config.task, run.config.obs, [tool], run.config.sim_freq)
    frames: list = []

    def act(frame):
        frames.append(frame)
        return sac.act(frame, language, deterministic=True)

    try:
        for seed in STARTS:
            run_episode(env, act, seed, options={"tool": tool}, observe=lambda obs: obs_arrays(obs, run.spec))
    finally:
        env.close()
    return frames


def main(run_dir: str, tools: str) -> None:
    try:  # before any work, so that a typo costs one line
        names = [get_tool(name).name for name in tools.split(",")]
        run = open_trained_run(run_dir)
    except (ToolError, EvaluationError) as exc:
        raise SystemExit(f"error: {exc}") from None
    trained = run.trained_sac_state()
    before = sac_from_state(run, trained)
    print(f"{run_dir}: mean |change| of the deterministic action after {ROUNDS} rounds (actions in [-1, 1])")
    for tool in names:
        language = -1 if run.table is None else int(run.table.rows(tool)[0])  # its first description
        frames = visited_frames(run, before, tool, language)
        start = np.array([before.act(f, language, deterministic=True) for f in frames])
        for name, options in OPTIONS.items():
            # the run's own rounds (10 episodes at medium), as findings section 9 measured them
            result = adapt_here(run, trained, tool, iterations=ROUNDS, episodes=None, seed=0, options=options)
            adapted = sac_from_state(run, result.sac_state)
            moved = np.array([adapted.act(f, language, deterministic=True) for f in frames]) - start
            print(f"{tool:<12} {name:<52} {np.abs(moved).mean():.3f}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: python scripts/actor_move.py RUN_DIR TOOL[,TOOL...]")
    main(*sys.argv[1:])
