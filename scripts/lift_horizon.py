"""Is lift's 25-step horizon what stops a trained policy succeeding? Runs each run's zero-shot
policy (``best.pt``, the mean action) on the test tools from the evaluation protocol's common
starts, for longer than the task's horizon, and prints the share of episodes inside the
success band at each step: if it keeps rising after step 25, the policy is lifting but too
slowly for the horizon; if it stays flat, more time would not help. Also the share that has
been inside the band at some step by then (the task's success, at step 25). The policy
observes no clock (its state, docs/tasks.md, holds no step count), so the same weights act
the same way past step 25.

    python scripts/lift_horizon.py runs/experiments/lift-medium/runs/*-seed? --steps 40
"""

from __future__ import annotations

import argparse

import numpy as np

from atla_ms.eval.evaluation import open_trained_run
from atla_ms.learners.adaptation import EvaluationPlan
from atla_ms.learners.local_adaptation import sac_from_state, torch_threads
from atla_ms.learners.rollout import description_row, obs_arrays
from atla_ms.tasks.episode import make_task_env, run_episode
from atla_ms.tasks.lift import LIFT
from atla_ms.tools.procedural import TEST_TOOLS

REPORTED = (15, 20, 25, 30, 35, 40, 50)


def in_band_by_step(env, act, reset_seed: int, steps: int, **episode) -> list[bool]:
    """One episode of ``act`` in an env made with ``max_episode_steps=steps``: whether the tool
    is inside the success band after each step. An episode ended early (the hand left the
    workspace) keeps its last state's answer for the steps it did not run."""
    run = run_episode(env, act, reset_seed, **episode)
    inside = [bool(info["success"][0]) for info in run.infos]
    return inside + [inside[-1]] * (steps - len(inside))


def success_by_step(run_dir: str, steps: int, episodes: int) -> np.ndarray:
    """(episodes over all test tools) x steps: whether the tool is inside the band after each step."""
    run = open_trained_run(run_dir)
    if run.config.task != "lift":
        raise SystemExit(f"{run_dir} is a {run.config.task} run: give lift runs")
    sac = sac_from_state(run, run.trained_sac_state())
    plan = EvaluationPlan(episodes=episodes)
    rows = []
    with torch_threads(run.config.torch_threads):  # as the protocol's own evaluation acts
        for tool in TEST_TOOLS:
            rows += _episodes(run, sac, plan, tool, steps)
    return np.array(rows)


def _episodes(run, sac, plan: EvaluationPlan, tool: str, steps: int) -> list[list[bool]]:
    """The K deterministic episodes of one test tool, from the protocol's common starts."""
    env = make_task_env("lift", run.config.obs, tools=[tool], sim_freq=run.config.sim_freq, max_episode_steps=steps)
    language_rows = None if run.table is None else run.table.rows(tool)
    rows = []
    try:
        for reset_seed, draw in plan.starts(tool):
            language = description_row(language_rows, draw)  # as the protocol's own evaluation draws it
            rows.append(
                in_band_by_step(
                    env,
                    lambda frame, language=language: sac.act(frame, language, deterministic=True),
                    reset_seed,
                    steps,
                    options={"tool": tool},
                    observe=lambda obs: obs_arrays(obs, run.spec),
                )
            )
    finally:
        env.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="trained lift run folders")
    parser.add_argument("--steps", type=int, default=40, help=f"episode length to run (the task's is {LIFT.horizon})")
    parser.add_argument("--episodes", type=int, default=40, help="deterministic episodes per test tool (K)")
    args = parser.parse_args()
    if args.steps <= LIFT.horizon:
        raise SystemExit(f"--steps must exceed the task's horizon ({LIFT.horizon}) to show what more time gives")
    shown = [s for s in REPORTED if s <= args.steps]
    print("in band after step N (the share of episodes there then) / by step N (there at some step so far,")
    print("the task's success at N = 25)")
    print("run | " + " | ".join(f"step {s}" for s in shown))
    for run_dir in args.runs:
        inside = success_by_step(run_dir, args.steps, args.episodes)
        cells = (f"{100 * inside[:, s - 1].mean():.1f}% / {100 * inside[:, :s].any(1).mean():.1f}%" for s in shown)
        print(f"{run_dir} | " + " | ".join(cells))


if __name__ == "__main__":
    main()
