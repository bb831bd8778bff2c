"""``atla-ms train``: one typed config (tyro), every field documented, saved in the run dir.

    atla-ms train --task push --method atla --obs state --iterations 20 --rollout-workers 2 --run-dir runs/push-atla
    atla-ms train --resume runs/push-atla          # continue exactly where it stopped
    atla-ms train --rollout-workers 0 ...          # in-process, no Ray

Inside ``ray job submit`` (RAY_ADDRESS is set) it connects to that cluster; otherwise it
starts a local Ray instance with bounded resources and no dashboard.
"""

from __future__ import annotations

import json
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.cli import Command
from atla_ms.learners.config import TrainConfig
from atla_ms.learners.run import Run
from atla_ms.learners.trainer import start_trainer
from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig, ray_session


@dataclass(frozen=True)
class TrainArgs:
    config: Annotated[TrainConfig, tyro.conf.arg(name="")] = field(default_factory=TrainConfig)
    runtime: Annotated[RuntimeConfig, tyro.conf.arg(name="")] = field(default_factory=RuntimeConfig)
    run_dir: Path | None = None
    """Where the run writes (default: runs/TASK-METHOD-seedN)."""
    resume: Path | None = None
    """Continue the run in this directory from its last checkpoint (its saved config wins)."""


def train(args: TrainArgs) -> int:
    if args.resume is not None:
        run = Run.open(args.resume, progress=True)
    else:
        c = args.config
        run = Run.create(c, args.run_dir or Path("runs") / f"{c.task}-{c.method}-seed{c.seed}")
    settings = {"run_dir": str(run.run_dir), "resume": args.resume is not None, "config": run.config.to_dict()}
    print(json.dumps({**settings, "runtime": asdict(args.runtime)}, indent=2))
    on_ray = args.runtime.rollout_workers > 0
    with ray_session(args.runtime) if on_ray else nullcontext():  # shuts down only a Ray it started
        trainer = start_trainer(run, RayRuntime(args.runtime) if on_ray else None, resume=args.resume is not None)
        try:
            trainer.train()
            total = trainer.learner.parameter_counts()["total"]
            print(
                f"done: {trainer.iteration} iterations, {trainer.episodes} episodes, {trainer.transitions} "
                f"transitions, {trainer.learner.updates} updates; {total} parameters"
            )
            kept_by = "deterministic score" if run.config.score_episodes else "running-average return"
            print(f"best checkpoint ({kept_by} {trainer.best:.3f}): {run.best_checkpoint}")
            print(f"logs: {run.run_dir / 'metrics.csv'}, TensorBoard: {run.run_dir / 'tb'}")
        finally:
            trainer.close()
    return 0


COMMANDS = {"train": Command(TrainArgs, train, "meta-train (or train a baseline) on Ray or in-process", __doc__)}
