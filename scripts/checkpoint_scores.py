"""Would a deterministic score on the training tools pick the checkpoint that starts best on new
tools? ``best.pt`` is kept by the running training return, which at push `large` picked badly in
both directions (docs/results/findings.md, section 11). For each run this scores ``best.pt`` and
``last.pt`` with the mean action from the evaluation protocol's common starts (K a tool) on the
run's own training tools, in the paper's units, so the two can be set beside their zero-shot on
the test tools (docs/results/push_large and push_large_last).

    python scripts/checkpoint_scores.py runs/experiments/push-large/runs/atla-seed? --episodes 20
"""

from __future__ import annotations

import argparse

import numpy as np

from atla_ms.eval.curves import paper_units
from atla_ms.eval.evaluation import open_trained_run
from atla_ms.eval.statistics import normal_interval
from atla_ms.learners.adaptation import EvaluationPlan
from atla_ms.learners.local_adaptation import sac_from_state, torch_threads

CHECKPOINTS = ("best", "last")


def checkpoint_scores(run_dir: str, episodes: int) -> dict[str, np.ndarray]:
    """Per checkpoint, the (tools x K) returns of its deterministic episodes on the training tools."""
    run = open_trained_run(run_dir, "last")
    policies = {name: sac_from_state(run, run.trained_sac_state(run.checkpoint(name))) for name in CHECKPOINTS}
    plan = EvaluationPlan(episodes=episodes)
    returns = {name: [] for name in CHECKPOINTS}
    with torch_threads(run.config.torch_threads):  # as the protocol's own evaluation acts
        for tool in run.tools:
            env = run.collection_env([tool])
            try:
                for name, sac in policies.items():
                    collector = run.collector(env, sac)
                    returns[name].append([r for r, _ in collector.evaluate(tool, plan.starts(tool))])
            finally:
                env.close()
    return {name: paper_units(run.config.task) * np.asarray(r, float) for name, r in returns.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="trained run folders holding best.pt and last.pt")
    parser.add_argument("--episodes", type=int, default=20, help="deterministic episodes per training tool (K)")
    args = parser.parse_args()
    print("| run | training tools | best.pt | last.pt | last - best, per tool on shared starts [95% CI over tools] |")
    print("|---|---|---|---|---|")
    for run_dir in args.runs:
        scores = checkpoint_scores(run_dir, args.episodes)
        per_tool = scores["last"].mean(1) - scores["best"].mean(1)  # paired by tool: the starts are shared
        change = normal_interval(per_tool).text(signed=True)
        print(
            f"| {run_dir} | {len(per_tool)} | {scores['best'].mean():.2f} | {scores['last'].mean():.2f} | {change} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
