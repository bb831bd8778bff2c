"""Experiments: train each method x seed, evaluate each run with the adaptation protocol,
and write one report directory. Resumable: finished runs and evaluations are skipped, a
half-finished run is resumed from its last checkpoint. Each (method, seed) is one
:class:`~atla_ms.eval.trial.Trial`; trials run one after another in this process, or, with
``concurrent_runs`` > 1, side by side as Ray Tune trials (:mod:`atla_ms.eval.fanout`).

    report_dir/
      runs/<method>[-<ablation>]-seed<k>/   one training run each (+ eval.json, timing.json)
      results.csv  experiment.json  table.md  curves.png  training.png  report.md

A run whose folder is gone but whose results ``experiment.json`` and ``results.csv`` keep
(a published page's, copied back) is carried rather than trained again (:mod:`~atla_ms.eval.ledger`).
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.arguments import CommaSeparated
from atla_ms.choices import Ablation, Budget, MethodName, ObsMode, TaskName, options
from atla_ms.errors import ConfigError, UserError
from atla_ms.eval.budgets import BUDGETS
from atla_ms.eval.curves import Curve
from atla_ms.eval.estimate import RunClock, estimate
from atla_ms.eval.fanout import run_on_tune
from atla_ms.eval.ledger import LEDGER, RESULTS, Ledger
from atla_ms.eval.plots import plot_training
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.eval.report import write_tables
from atla_ms.eval.results_file import write_results_csv
from atla_ms.eval.trial import Trial
from atla_ms.learners.ablations import get_ablation
from atla_ms.learners.adaptation import PAPER_ROUND_EPISODES, check_rounds
from atla_ms.learners.adaptation_options import AdaptationOptions, AdaptationRecipe
from atla_ms.learners.config import TrainConfig
from atla_ms.learners.methods import get_method
from atla_ms.learners.reptile import ReptileConfig
from atla_ms.runtime.ray_runtime import RuntimeConfig, ray_session


@dataclass(frozen=True)
class ExperimentConfig:
    task: TaskName = "push"
    methods: CommaSeparated[MethodName] = ("atla", "at", "sac-la", "sac")
    """Comma-separated methods (see docs/learners.md)."""
    seeds: int = 3
    """Training seeds per method."""
    budget: Budget = "small"
    ablation: Ablation | None = None
    """Train every run with this ablation; name only the methods it applies to (e.g. --methods atla)."""
    tools: CommaSeparated[str] | None = None
    """Training tools (default: the train split)."""
    test_tools: CommaSeparated[str] | None = None
    """Adaptation tools (default: the test split)."""
    rollout_workers: int = 2
    """0 trains and adapts in-process; otherwise on Ray with this many rollout actors."""
    eval_seeds: int = 1
    """Adaptation runs per trained run and test tool (each with its own seed): more of them
    average out the adaptation's own noise."""
    obs: ObsMode = "state"
    eval_episodes: int | None = None
    """K deterministic evaluation episodes per evaluation point (default: the budget's)."""
    adapt_episodes: int | None = None
    """Exploration episodes per adaptation round (default: the budget's; 20, the paper's, from
    medium up)."""
    adaptation: Annotated[AdaptationRecipe, tyro.conf.arg(name="")] = field(default_factory=AdaptationOptions)
    """How every run adapts to the test tools."""
    concurrent_runs: int = 1
    """Runs trained and evaluated at the same time, as Ray Tune trials in placement groups of
    their own (on a cluster: as many as its CPUs allow). 1: one after another in this process."""
    max_failures: int = 2
    """With concurrent runs: retries of a run whose process or node died, each resuming from
    the run's last checkpoint."""
    max_new_runs: int | None = None
    """Train and evaluate at most this many runs that are not done yet, then report the runs
    done so far: a sitting shorter than the experiment (run it again to go on; 0: report
    only; None: all)."""
    extra: Annotated[dict, tyro.conf.Suppress] = field(default_factory=dict)
    """More TrainConfig fields for every run, overriding the budget's (tests and benchmarks)."""

    def __post_init__(self):
        for name, value, choice in (("budget", self.budget, Budget), ("task", self.task, TaskName)):
            if value not in options(choice):
                raise ConfigError(f"unknown {name} {value!r}: choose one of {', '.join(options(choice))}")
        if not self.methods:
            raise ConfigError("methods is empty: name at least one (atla, at, sac-la, sac, ...)")
        for method in self.methods:
            get_method(method)
        if self.ablation is not None:
            ablation = get_ablation(self.ablation)
            unaffected = [m for m in self.methods if not ablation.applies_to(m)]
            if unaffected:
                raise ConfigError(
                    f"ablation {self.ablation} changes {ablation.changes}, which these methods do not use: "
                    f"{', '.join(unaffected)}; drop them from --methods"
                )
        for name in ("seeds", "eval_seeds", "concurrent_runs", "adapt_episodes"):
            if getattr(self, name) is not None and getattr(self, name) < 1:
                raise ConfigError(f"{name.replace('_', ' ')} must be 1 or more, not {getattr(self, name)}")
        if self.rollout_workers < 0:
            raise ConfigError(f"rollout workers must be 0 (in-process) or more, not {self.rollout_workers}")
        if self.max_new_runs is not None and self.max_new_runs < 0:
            raise ConfigError(f"max new runs must be 0 (report what is done) or more, not {self.max_new_runs}")
        if self.max_failures < 0:
            raise ConfigError(f"max failures must be 0 or more, not {self.max_failures}")

    @property
    def name(self) -> str:
        """The default report folder's name: TASK-BUDGET[-ABLATION]."""
        return f"{self.task}-{self.budget}{'-' + self.ablation if self.ablation else ''}"


def quickstart_config(
    budget: Budget = "quick",
    tools: tuple[str, ...] | None = None,
    test_tools: tuple[str, ...] | None = None,
    episodes: int | None = None,
    rollout_workers: int = 2,
) -> ExperimentConfig:
    """The main job as an experiment: ATLA on push, one seed, adapted in ``episodes``-episode
    rounds (None: the paper's 20 whatever the training budget, since in the ``quick`` budget's
    own 2-episode rounds its runs lose reward while adapting, docs/results/findings.md section
    15; ``tiny``, a test budget, keeps its own)."""
    check_rounds(None, episodes)
    if episodes is None and budget != "tiny":
        episodes = PAPER_ROUND_EPISODES
    return ExperimentConfig(
        task="push", methods=("atla",), seeds=1, budget=budget, tools=tools, test_tools=test_tools,
        adapt_episodes=episodes, rollout_workers=rollout_workers,
    )  # fmt: skip


def _train_config(exp: ExperimentConfig, method: str, seed: int) -> TrainConfig:
    b = BUDGETS[exp.budget]
    config = TrainConfig(
        task=exp.task,
        method=method,
        obs=exp.obs,
        iterations=b.iterations,
        base_iterations=b.base_iterations,
        episodes_per_collect=b.episodes_per_collect,
        seed=seed,
        tools=exp.tools,
        reptile=ReptileConfig(base_init_transitions=b.base_init_transitions),
        running_average=b.running_average,
    )
    if exp.ablation is not None:
        config = get_ablation(exp.ablation).train(config)
    return replace(config, **exp.extra) if exp.extra else config


def _run_name(method: str, ablation: str | None, seed: int) -> str:
    return f"{method}{'-' + ablation if ablation else ''}-seed{seed}"


def experiment_trials(exp: ExperimentConfig, report_dir: Path) -> list[Trial]:
    """One trial per (method, seed), in the order of the report (validates every config)."""
    protocol = experiment_protocol(exp)
    return [
        Trial(
            _run_name(method, exp.ablation, seed),
            report_dir / "runs" / _run_name(method, exp.ablation, seed),
            _train_config(exp, method, seed),
            protocol,
            exp.rollout_workers,
        )
        for method in exp.methods
        for seed in range(exp.seeds)
    ]


def experiment_protocol(exp: ExperimentConfig) -> AdaptationProtocol:
    b = BUDGETS[exp.budget]
    return AdaptationProtocol(
        iterations=b.adapt_iterations,
        episodes_per_iteration=b.adapt_episodes if exp.adapt_episodes is None else exp.adapt_episodes,
        tools=exp.test_tools,
        eval_seeds=tuple(range(exp.eval_seeds)),
        eval_episodes=b.eval_episodes if exp.eval_episodes is None else exp.eval_episodes,
        eval_every=b.eval_every,
        options=exp.adaptation,
    )


def run_experiment(exp: ExperimentConfig, report_dir: str | Path, progress: bool = True) -> dict[str, Path]:
    # Absolute: a Tune trial runs in a working directory of its own, perhaps on another node.
    report_dir = Path(report_dir).resolve()
    trials = experiment_trials(exp, report_dir)
    started = time.perf_counter()
    ledger = Ledger.read(report_dir)
    results = _carried(trials, ledger)  # run name -> its curves, in the order runs finish
    pending = [t for t in trials if t.name not in results]
    to_do = [t for t in pending if t.recorded_curves() is None]
    if exp.max_new_runs is not None and len(to_do) > exp.max_new_runs:
        later = to_do[exp.max_new_runs :]
        print(f"[experiment] {len(later)} run(s) left for a later sitting: {', '.join(t.name for t in later)}")
        pending, to_do = [t for t in pending if t not in later], to_do[: exp.max_new_runs]
        if not results and not pending:
            raise UserError(
                f"no run of {report_dir} is done yet, so there is nothing to report: give --max-new-runs 1 or more"
            )
    expected = None
    if progress and len(to_do) > 1:
        expected = estimate(to_do, exp.concurrent_runs)
        print(expected.line(), flush=True)

    def save(finished: dict[str, list[Curve]]) -> None:
        """Adds the runs of ``finished`` (by name: trained and evaluated in their folders) to
        the ledger, then writes results.csv and the ledger of every run done so far (as a
        session may end here)."""
        for t in pending:
            if t.name in finished and t.name not in results:
                results[t.name] = finished[t.name]
                ledger.record(t, finished[t.name])
        done = [t for t in trials if t.name in results]
        write_results_csv(report_dir / RESULTS, [c for t in done for c in results[t.name]])
        ledger.write([t.name for t in done])

    if exp.concurrent_runs == 1:
        clock = RunClock(len(pending), expected.per_run_s if expected else None)
        for trial in pending:
            run_started = time.perf_counter()
            save({trial.name: trial.run(progress)})
            print(clock.finished(trial.name, time.perf_counter() - run_started), flush=True)
    else:
        for t in pending:
            if t not in to_do:
                print(f"[experiment] {t.name}: trained and evaluated already, skipping")
        if to_do:
            print(f"[experiment] {len(to_do)} run(s) on Ray Tune, up to {exp.concurrent_runs} at a time")
            with ray_session(RuntimeConfig(rollout_workers=exp.rollout_workers)):
                run_on_tune(to_do, report_dir / "tune", exp.concurrent_runs, exp.max_failures, save, pending)
        save({t.name: c for t in pending if t.name not in results and (c := t.recorded_curves()) is not None})
    curves = [c for t in trials if t.name in results for c in results[t.name]]
    return write_report(report_dir, exp, curves, ledger, trials[0].protocol, time.perf_counter() - started)


def _carried(trials: list[Trial], ledger: Ledger) -> dict[str, list[Curve]]:
    """The curves of runs without a folder here (gone, or trained on another machine) that the
    ledger and results.csv of the report folder keep for exactly these trials
    (:mod:`~atla_ms.eval.ledger`). A run folder, finished or not, is what counts where it exists."""
    carried = {}
    for t in trials:
        if t.run_dir.exists():
            continue
        curves = ledger.carried(t)
        if curves is not None:
            carried[t.name] = curves
            print(f"[experiment] {t.name}: carried from {LEDGER} and {RESULTS} (no run folder), skipping")
    return carried


def write_report(
    report_dir: Path,
    exp: ExperimentConfig,
    curves: list[Curve],
    ledger: Ledger,
    protocol: AdaptationProtocol,
    session_s: float,
) -> dict[str, Path]:
    """The report folder (:func:`~atla_ms.eval.report.write_tables`), training curves, and a
    ``report.md`` that starts with what was run: budget, seeds, machine, times, protocol.
    Times, parameters and training curves come from the ledger, so carried runs count too."""
    evaluation = (
        f"{protocol.eval_episodes} deterministic evaluation episodes (mean action, the same {protocol.eval_episodes} "
        f"start states and descriptions per tool for every method and seed) before the first round, every "
        f"{protocol.eval_every} rounds and after the last"
        if protocol.eval_episodes
        else "no evaluation episodes: metrics on the exploration returns (the first cut's protocol)"
    )
    runs = ledger.entries
    times = {name: e["timing"] for name, e in runs.items()}
    params = {name: e["parameters"] for name, e in runs.items() if e["parameters"]}
    b = BUDGETS[exp.budget]
    total = sum(t.get("train_s", 0) + t.get("eval_s", 0) for t in times.values())
    changed = ", ".join(f"{k}={v}" for k, v in protocol.options.changed.items())
    variant = f"the paper's Alg. 2 with {changed}" if changed else "the paper's Alg. 2"
    preamble = [
        f"- budget `{exp.budget}`: {b.iterations} meta iterations x B={b.base_iterations} collections "
        f"x {b.episodes_per_collect} episodes = {b.training_episodes} training episodes per run (multi-task methods: "
        f"the same number); adaptation B_nu={protocol.iterations} rounds "
        f"x {protocol.episodes_per_iteration} episodes per test tool, adapting with {variant}",
        f"- seeds: {exp.seeds} training x {len(protocol.eval_seeds)} adaptation; observation: {exp.obs}; "
        f"rollout workers: {exp.rollout_workers}",
        *(
            [f"- runs done: {len(ledger.entries)} of {planned} (the rest for a later sitting)"]
            if len(ledger.entries) < (planned := len(exp.methods) * exp.seeds)
            else []
        ),
        f"- machine: {platform.node()}, {platform.machine()}, {os.cpu_count()} CPUs; wall time of all runs: "
        f"{total / 60:.1f} min (this invocation: {session_s / 60:.1f} min)",
        "- parameters: " + ", ".join(f"{k}: {v['total']}" for k, v in params.items()),
        f"- evaluation: {evaluation}",
        "",
        "![training](training.png)",
        "",
    ]
    title = f"{exp.task}: {', '.join(exp.methods)}{' (' + exp.ablation + ')' if exp.ablation else ''}"
    paths = write_tables(report_dir, curves, title, None if exp.ablation else exp.task, preamble=preamble)
    paths["training"] = plot_training(report_dir / "training.png", {name: e["training"] for name, e in runs.items()})
    return paths
