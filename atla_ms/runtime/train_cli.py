"""``atla-ms train``: one typed config (tyro), every field documented, saved in the run dir.

    atla-ms train --task push --method atla --obs state --iterations 20 --rollout-workers 2 --run-dir runs/push-atla
    atla-ms train --resume runs/push-atla          # continue exactly where it stopped
    atla-ms train --rollout-workers 0 ...          # in-process, no Ray

Inside ``ray job submit`` (RAY_ADDRESS is set) it connects to that cluster; otherwise it
starts a local Ray instance with bounded resources and no dashboard.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.learners.trainer import TrainConfig, Trainer, _to_jsonable
from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig


@dataclass
class TrainArgs:
    config: Annotated[TrainConfig, tyro.conf.arg(name="")] = field(default_factory=TrainConfig)
    runtime: Annotated[RuntimeConfig, tyro.conf.arg(name="")] = field(default_factory=RuntimeConfig)
    run_dir: Path | None = None
    """Where the run writes (default: runs/TASK-METHOD-seedN)."""
    resume: Path | None = None
    """Continue the run in this directory from its last checkpoint (its saved config wins)."""


def main(argv: list[str]) -> int:
    from atla_ms.cli import UserError

    args = tyro.cli(TrainArgs, args=argv, prog="atla-ms train", description=__doc__)
    if args.resume is not None:
        run_dir = args.resume
        config_path = run_dir / "config.json"
        if not config_path.is_file():
            raise UserError(f"cannot resume {run_dir}: no config.json there (is it a run directory?)")
        config = TrainConfig.from_dict(json.loads(config_path.read_text()))
    else:
        config = args.config
        run_dir = args.run_dir or Path("runs") / f"{config.task}-{config.method}-seed{config.seed}"
    runtime = RayRuntime(args.runtime) if args.runtime.rollout_workers > 0 else None
    print(
        json.dumps(
            {
                "run_dir": str(run_dir),
                "resume": args.resume is not None,
                "config": asdict(config),
                "runtime": asdict(args.runtime),
            },
            indent=2,
            default=_to_jsonable,
        )
    )
    trainer = Trainer(config, run_dir, resume=args.resume is not None, runtime=runtime)
    try:
        best = trainer.run()
        counts = trainer.parameter_counts()
        print(
            f"done: {trainer.iteration} iterations, {trainer.episodes} episodes, {trainer.transitions} transitions, {trainer.learner.updates} updates; {counts['total']} parameters"
        )
        print(f"best checkpoint (running-average return {trainer.best:.3f}): {best}")
        print(f"logs: {run_dir / 'metrics.csv'}, TensorBoard: {run_dir / 'tb'}")
    finally:
        trainer.close()
        if runtime is not None:
            import ray

            ray.shutdown()
    return 0
