"""``atla-ms evaluate``, ``experiment`` and ``quickstart``: adapt trained runs to the test
tools with the adaptation protocol, and train methods x seeds to evaluate them."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.arguments import CommaSeparated
from atla_ms.choices import Budget
from atla_ms.cli import Command
from atla_ms.errors import UserError
from atla_ms.eval.experiment import ExperimentConfig
from atla_ms.eval.protocol import AdaptationProtocol


def print_report(paths: dict) -> None:
    print()
    print(Path(paths["table"]).read_text())
    print(Path(paths["aggregates"]).read_text())
    for key in ("report", "results", "curves", "intervals", "training"):
        if key in paths:
            print(f"{key}: {paths[key]}")


@dataclass(frozen=True)
class Evaluate:
    run_dirs: tyro.conf.Positional[tuple[Path, ...]]
    """Trained run folders."""
    protocol: Annotated[AdaptationProtocol, tyro.conf.arg(name="")] = field(default_factory=AdaptationProtocol)
    out: Path | None = None
    """Report folder, each run's curves under OUT/runs (default: RUN_DIR/eval); the runs' own eval.json stay."""
    again: bool = False
    """Adapt every run anew (default: a run already adapted into OUT with this protocol is read back)."""
    rollout_workers: int = 2
    """Ray rollout workers; 0 adapts in-process."""


def evaluate(o: Evaluate) -> int:
    from atla_ms.eval.records import evaluate_runs
    from atla_ms.eval.report import write_tables
    from atla_ms.learners.run import Run

    if not o.run_dirs:
        raise UserError("give one or more trained run folders: atla-ms evaluate RUN_DIR [RUN_DIR ...]")
    out = o.out or o.run_dirs[0] / "eval"
    curves = evaluate_runs(list(o.run_dirs), o.protocol, out, o.rollout_workers, again=o.again)
    tasks = {Run.read_config(Path(d)).task for d in o.run_dirs}
    task = tasks.pop() if len(tasks) == 1 else None  # the paper's rows and directions, for one task
    per_round = o.protocol.episodes_per_iteration or "the run's own"
    rounds = f"{o.protocol.iterations} rounds of {per_round} episodes"
    paths = write_tables(out, curves, f"{task or 'several tasks'}: adaptation to test tools, {rounds}", task)
    print_report({**paths, "training": o.run_dirs[0] / "metrics.csv"})
    return 0


@dataclass(frozen=True)
class Experiment:
    config: Annotated[ExperimentConfig, tyro.conf.arg(name="")] = field(default_factory=ExperimentConfig)
    out: Path | None = None
    """Report folder (default: runs/experiments/TASK-BUDGET[-ABLATION])."""


def experiment(o: Experiment) -> int:
    from atla_ms.eval.experiment import run_experiment

    print_report(run_experiment(o.config, o.out or Path("runs/experiments") / o.config.name))
    return 0


@dataclass(frozen=True)
class Quickstart:
    run_dir: Path = Path("runs/quickstart")
    budget: Budget = "quick"
    tools: CommaSeparated[str] | None = None
    """Training tools (default: the train split)."""
    test_tools: CommaSeparated[str] | None = None
    """Adaptation tools (default: the test split)."""
    episodes: int | None = None
    """Exploration episodes per adaptation round (default: the paper's 20 at every budget but the
    tiny test budget; the quick budget's own 2-episode rounds lower the reward while adapting:
    docs/results/findings.md, section 15)."""
    rollout_workers: int = 2
    """Ray rollout workers; 0 trains and adapts in-process."""


def quickstart(o: Quickstart) -> int:
    """The main job: a short ATLA meta-training on pushing, then adaptation to the test tools."""
    from atla_ms.eval.experiment import quickstart_config, run_experiment

    exp = quickstart_config(o.budget, o.tools, o.test_tools, o.episodes, o.rollout_workers)
    print(
        f"quickstart: ATLA meta-training on the pushing task (budget '{exp.budget}'), "
        f"then adaptation to each test tool; everything goes to {o.run_dir}/"
    )
    print_report(run_experiment(exp, o.run_dir))
    return 0


COMMANDS = {
    "evaluate": Command(Evaluate, evaluate, "adapt trained runs to the test tools: results.csv, tables, curves"),
    "experiment": Command(Experiment, experiment, "train and evaluate methods x seeds into one report (resumable)"),
    "quickstart": Command(Quickstart, quickstart, "the main job: short ATLA meta-training on pushing + adaptation"),
}
