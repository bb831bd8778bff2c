"""The adaptation protocol's own noise: the same trained run evaluated twice with different
samples of evaluation starts (``eval_set`` 0 and 1, the same adaptation seed, so the same
exploration and updates), against the first cut's figure, one 2-episode exploration point
with identical weights under two adaptation seeds.

Figures, in the paper's units:
- SD of one evaluation point (K deterministic episodes) with the same weights, RMS over tools
  and points; baseline: SD of one exploration point at the zero-shot iteration (target: <= 1.0
  in absolute terms; docs/results/history.md, "The protocol's noise", has the figures measured);
- SD of each metric between the two evaluation samples (the evaluation's own noise), and
  between two adaptation seeds with the same evaluation starts (like for like with the
  baseline, which includes the adaptation's noise), RMS over tools; baseline: the SD of the
  first cut's "best" (max over exploration points) between two adaptation seeds.

Set ATLA_MS_BENCH_RUN to a trained push run (e.g. runs/quickstart/runs/atla-seed0) to measure a
real policy; otherwise a 2-iteration run is trained first (a nearly untrained policy).
ATLA_MS_BENCH_EVAL_EPISODES sets K (default 10), ATLA_MS_BENCH_EVAL_EVERY the updates between
evaluation points (default 2).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from atla_ms.eval.evaluation import evaluate_run
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.learners import Run, TrainConfig, start_trainer
from benchmarks.common import Figure

TOOLS = ("crowbar", "trowel", "spoon")


def _rms_half_difference(a: list[float], b: list[float]) -> float:
    """The SD of one measurement estimated from pairs of measurements of the same thing."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return float(np.sqrt(np.mean(d**2 / 2)))


def _trained_run(tmp: Path) -> Path:
    if os.environ.get("ATLA_MS_BENCH_RUN"):
        return Path(os.environ["ATLA_MS_BENCH_RUN"])
    config = TrainConfig(method="atla", iterations=2, episodes_per_collect=2, base_iterations=2)
    trainer = start_trainer(Run.create(config, tmp / "run", progress=False), progress=False)
    trainer.train()
    trainer.close()
    return tmp / "run"


def run(quick: bool = False) -> list[Figure]:
    tools = TOOLS if quick else None
    iterations = 4 if quick else 10
    episodes = int(os.environ.get("ATLA_MS_BENCH_EVAL_EPISODES", 10))
    every = int(os.environ.get("ATLA_MS_BENCH_EVAL_EVERY", 2))
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = _trained_run(Path(tmp))
        # the run's own rounds (2 episodes for the run trained here), as the first cut had them
        common = dict(
            iterations=iterations, episodes_per_iteration=None, tools=tools, eval_episodes=episodes, eval_every=every
        )
        first = evaluate_run(run_dir, AdaptationProtocol(**common, eval_seeds=(0, 1), eval_set=0), progress=False)
        second = evaluate_run(run_dir, AdaptationProtocol(**common, eval_seeds=(0,), eval_set=1), progress=False)
    a = {c.tool: c for c in first if c.eval_seed == 0}
    a1 = {c.tool: c for c in first if c.eval_seed == 1}
    b = {c.tool: c for c in second}
    names = sorted(a)
    point_sd = _rms_half_difference(
        [x for t in names for x in a[t].eval_returns], [x for t in names for x in b[t].eval_returns]
    )
    explore_sd = _rms_half_difference([a[t].returns[0] for t in names], [a1[t].returns[0] for t in names])
    old_best_sd = _rms_half_difference([a[t].explore_best for t in names], [a1[t].explore_best for t in names])
    figures = [
        Figure(
            f"SD of one eval point, K={episodes}, every {every} (exploration point)",
            point_sd,
            explore_sd,
            "reward",
            False,
        ),
        Figure("SD of one eval point against the target 1.0", point_sd, 1.0, "reward", False, target=1.0),
    ]
    for metric in ("best", "first", "final", "mean"):
        sd = _rms_half_difference([getattr(a[t], metric) for t in names], [getattr(b[t], metric) for t in names])
        figures.append(
            Figure(f"SD of {metric}, other eval starts (first cut's best)", sd, old_best_sd, "reward", False)
        )
    # Like for like with the first cut's figure: another adaptation seed (other exploration and
    # updates) and the same evaluation starts.
    for metric in ("best", "final", "mean"):
        sd = _rms_half_difference([getattr(a[t], metric) for t in names], [getattr(a1[t], metric) for t in names])
        figures.append(
            Figure(f"SD of {metric}, other adaptation seed (first cut's best)", sd, old_best_sd, "reward", False)
        )
    return figures
