"""The adaptation protocol (paper Sec. 5, Alg. 2) as an interface: given a run directory,
load its best checkpoint (highest running-average training return), adapt to each test tool
with its descriptions for B_nu iterations, and record the reward of every iteration. The
adaptations run on Ray rollout workers and learner actors like training (one job per worker at
a time), or in this process with ``rollout_workers=0``.

The paper's metric per tool is the highest reward reached during adaptation; the final
reward is reported beside it. Mean and std are over training seeds (and evaluation seeds).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from atla_ms.errors import UserFacingError
from atla_ms.learners.adaptation import RewardCurve


class EvaluationError(ValueError, UserFacingError):
    """A run that cannot be evaluated (missing, no checkpoint, unknown tool)."""


@dataclass(frozen=True)
class AdaptationProtocol:
    iterations: int = 10
    """B_nu: adaptation iterations (collect + update) per tool."""
    episodes_per_iteration: int | None = None
    """Episodes per iteration (default: the run's episodes per collection)."""
    tools: tuple[str, ...] | None = None
    """Tools to adapt to (default: the test split)."""
    eval_seeds: tuple[int, ...] = (0,)
    """Seeds of the adaptation runs (each gives one curve per tool)."""


def protocol_for(iterations: int, episodes: int | None, tools: list[str] | None, seeds: int) -> AdaptationProtocol:
    return AdaptationProtocol(
        iterations=iterations,
        episodes_per_iteration=episodes,
        tools=tuple(tools) if tools else None,
        eval_seeds=tuple(range(seeds)),
    )


@dataclass
class Curve(RewardCurve):
    method: str
    train_seed: int
    eval_seed: int
    tool: str
    returns: list[float]
    successes: list[float] = field(default_factory=list)


def _open_run(run_dir: Path):
    from atla_ms.learners.trainer import TrainConfig, Trainer

    if not run_dir.is_dir():
        raise EvaluationError(f"run directory {run_dir} does not exist")
    config_path, best = run_dir / "config.json", run_dir / "checkpoints" / "best.pt"
    if not config_path.is_file() or not best.is_file():
        raise EvaluationError(
            f"{run_dir} has no {'config.json' if not config_path.is_file() else 'checkpoints/best.pt'}: train it first ('atla-ms train --run-dir {run_dir}')"
        )
    config = TrainConfig.from_dict(json.loads(config_path.read_text()))
    return Trainer(config, run_dir, progress=False, read_only=True), best


def evaluate_run(
    run_dir: str | Path,
    protocol: AdaptationProtocol = AdaptationProtocol(),
    progress: bool = True,
    rollout_workers: int = 0,
) -> list[Curve]:
    """Adaptation curves of one run, one per (tool, evaluation seed), in that order.
    ``rollout_workers`` > 0 adapts on Ray with that many workers; 0 in this process."""
    from tqdm import tqdm

    from atla_ms.learners.adaptation import adapt, trained_sac_state
    from atla_ms.tools import get_tool, tool_names

    run_dir = Path(run_dir)
    if rollout_workers < 0:
        raise EvaluationError(f"rollout workers must be 0 (in-process) or more, not {rollout_workers}")
    tools = list(protocol.tools or tool_names("test"))
    for name in tools:
        get_tool(name)  # an unknown tool fails here, before any work
    trainer, best = _open_run(run_dir)
    jobs = [(t, s) for t in tools for s in protocol.eval_seeds]
    bar = tqdm(total=len(jobs), desc=f"adapting {run_dir.name}", unit="tool", disable=not progress)
    try:
        sac_state = trained_sac_state(trainer, best)
        if rollout_workers > 0:
            results = _adapt_on_ray(trainer, sac_state, jobs, protocol, rollout_workers, bar)
        else:
            results = []
            for tool, seed in jobs:
                results.append(
                    adapt(trainer, sac_state, tool, protocol.iterations, protocol.episodes_per_iteration, seed)
                )
                bar.update(1)
    finally:
        bar.close()
        trainer.close()
    return [Curve(trainer.method.name, trainer.config.seed, r.seed, r.tool, r.returns, r.successes) for r in results]


def _adapt_on_ray(
    trainer, sac_state: dict, jobs: list[tuple[str, int]], protocol: AdaptationProtocol, rollout_workers: int, bar
) -> list:
    from atla_ms.runtime.ray_adaptation import RayAdaptation
    from atla_ms.runtime.ray_runtime import RuntimeConfig, ray_session

    config = RuntimeConfig(rollout_workers=min(rollout_workers, len(jobs)))
    with ray_session(config):
        adaptation = RayAdaptation(trainer, config)
        try:
            return adaptation.run(
                sac_state,
                jobs,
                protocol.iterations,
                protocol.episodes_per_iteration,
                on_done=lambda r: (bar.update(1), bar.set_postfix(tool=r.tool, best=f"{r.best:.2f}")),
            )
        finally:
            adaptation.close()


def log_curves(run_dir: Path, curves: list[Curve]) -> Path:
    """The adaptation curves as TensorBoard scalars beside the run's training logs
    (``tb/eval``): ``eval/<tool>/return`` per adaptation iteration (mean over evaluation
    seeds), and the mean over tools of the best and final rewards. A new evaluation replaces
    the last one's events."""
    import shutil

    from torch.utils.tensorboard import SummaryWriter

    directory = Path(run_dir) / "tb" / "eval"
    shutil.rmtree(directory, ignore_errors=True)
    writer = SummaryWriter(str(directory))
    try:
        for tool in dict.fromkeys(c.tool for c in curves):
            returns = np.mean([c.returns for c in curves if c.tool == tool], axis=0)
            for i, value in enumerate(returns):
                writer.add_scalar(f"eval/{tool}/return", float(value), i + 1)
        writer.add_scalar("eval/mean_best", float(np.mean([c.best for c in curves])), 0)
        writer.add_scalar("eval/mean_final", float(np.mean([c.final for c in curves])), 0)
    finally:
        writer.close()
    return directory


def save_curves(path: Path, curves: list[Curve], protocol: AdaptationProtocol) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_text(json.dumps({"protocol": asdict(protocol), "curves": [asdict(c) for c in curves]}, indent=1))
    tmp.replace(path)
    return path


def load_curves(path: Path, protocol: AdaptationProtocol | None = None) -> list[Curve] | None:
    """Cached curves, or None when absent or made with another protocol."""
    if not path.is_file():
        return None
    data = json.loads(path.read_text())
    if protocol is not None and data["protocol"] != json.loads(json.dumps(asdict(protocol))):
        return None
    return [Curve(**c) for c in data["curves"]]


def summarize(curves: list[Curve]) -> dict[tuple[str, str], dict[str, float]]:
    """(method, tool) -> mean/std over seeds of the best, final and first reward."""
    groups: dict[tuple[str, str], list[Curve]] = {}
    for c in curves:
        groups.setdefault((c.method, c.tool), []).append(c)
    out = {}
    for key, cs in groups.items():
        out[key] = {"n": len(cs)}
        for metric in ("best", "final", "first"):
            values = np.array([getattr(c, metric) for c in cs])
            out[key].update({f"{metric}_mean": float(values.mean()), f"{metric}_std": float(values.std())})
    return out
