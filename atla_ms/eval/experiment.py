"""Experiments: train each method x seed, evaluate each run with the adaptation protocol,
and write one report directory. Resumable: finished runs and evaluations are skipped, a
half-finished run is resumed from its last checkpoint. Each (method, seed) is one
:class:`~atla_ms.eval.trial.Trial`; trials run one after another in this process, or, with
``concurrent_runs`` > 1, side by side as Ray Tune trials (:mod:`atla_ms.eval.fanout`).

    report_dir/
      runs/<method>[-<ablation>]-seed<k>/   one training run each (+ eval.json, timing.json)
      results.csv  table.md  curves.png  training.png  report.md
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

from atla_ms.atomic import write_text_atomic
from atla_ms.choices import Ablation, Budget, MethodName, ObsMode, TaskName, options
from atla_ms.errors import ConfigError
from atla_ms.eval.estimate import RunClock, estimate
from atla_ms.eval.fanout import run_on_tune
from atla_ms.eval.protocol import AdaptationProtocol, Curve, method_label
from atla_ms.eval.report import (
    markdown_table,
    paper_table,
    plot_curves,
    plot_training,
    write_aggregates,
    write_results_csv,
)
from atla_ms.eval.trial import Trial, evaluate_and_record, recorded_evaluation
from atla_ms.learners.config import ABLATION_LANGUAGE, CORPUS_EDITS, TrainConfig
from atla_ms.learners.methods import get_method
from atla_ms.learners.reptile import ReptileConfig
from atla_ms.learners.run import Run
from atla_ms.runtime.ray_runtime import RuntimeConfig, ray_session

#: Budgets: meta iterations, episodes per collection, base iterations B, adaptation iterations
#: B_nu, exploration episodes per adaptation iteration, deterministic evaluation episodes K
#: per evaluation point and how many updates apart the points are, the meta transitions a
#: fresh base buffer starts with, and the episodes per training tool of the running average
#: that picks best.pt.
#:
#: ``medium`` is 1/30 of the paper's transitions (3,350 episodes: 84k transitions on push
#: and lift, 134k on sweep and hammer), split as the pilot in docs/results.md chose (67
#: iterations of 10-episode collections beat 333 of 2-episode ones at equal data). It
#: scales the base buffer's start with the episodes per collection (1000 x episodes / 20),
#: so that the inner loop's share of own-tool samples is the paper's (about 23% of a batch
#: after the first collection, 50% after the fifth), and its running average spans one visit
#: of a tool (B x episodes; ``paper`` follows the same rule, 100). ``quick`` and ``small``
#: keep the first cut's 1000 and 10 (their published results used them): there 3% to 14% of
#: a batch is the tool's own. Adaptation keeps 2 episodes per round at every budget but
#: ``paper`` (20), as the pilot measured it.
BUDGETS = {
    "tiny": dict(
        iterations=2, episodes_per_collect=1, base_iterations=2, adapt_iterations=2, adapt_episodes=1,
        eval_episodes=2, eval_every=1, base_init_transitions=1000, running_average=10,
    ),
    "quick": dict(
        iterations=30, episodes_per_collect=2, base_iterations=5, adapt_iterations=10, adapt_episodes=2,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=10,
    ),
    "small": dict(
        iterations=100, episodes_per_collect=2, base_iterations=5, adapt_iterations=10, adapt_episodes=2,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=10,
    ),
    "medium": dict(
        iterations=67, episodes_per_collect=10, base_iterations=5, adapt_iterations=10, adapt_episodes=2,
        eval_episodes=40, eval_every=5, base_init_transitions=500, running_average=50,
    ),
    "paper": dict(
        iterations=1000, episodes_per_collect=20, base_iterations=5, adapt_iterations=10, adapt_episodes=20,
        eval_episodes=40, eval_every=5, base_init_transitions=1000, running_average=100,
    ),
}  # fmt: skip

#: Ablations: what each changes in the training config.
ABLATIONS = {
    "no-meta-buffer": "ATLA without the meta replay buffer (paper Sec. 5 ablation)",
    "crowbar-single-sentence": "the crowbar described only by 'A crowbar is a long and thin bar.' (paper Fig. 5a)",
    "trowel-no-handle": "'handle' removed from all of the trowel's descriptions (paper Fig. 5b)",
    "random-language": "each description replaced by a fixed standard-normal vector of the same size (a control)",
    "random-language-matched": "as random-language, with the descriptions' per-dimension mean and spread (a control)",
}

assert options(Budget) == tuple(BUDGETS) and options(Ablation) == tuple(ABLATIONS), "choices.py lists them"


@dataclass(frozen=True)
class ExperimentConfig:
    task: TaskName = "push"
    methods: tuple[MethodName, ...] = ("atla", "at", "sac-la", "sac")
    seeds: int = 3
    """Training seeds per method."""
    budget: Budget = "small"
    ablation: Ablation | None = None
    tools: tuple[str, ...] | None = None
    """Training tools (default: the train split)."""
    test_tools: tuple[str, ...] | None = None
    """Adaptation tools (default: the test split)."""
    rollout_workers: int = 2
    """0 trains and adapts in-process; otherwise on Ray with this many rollout actors."""
    eval_seeds: int = 1
    """Adaptation runs per trained run and test tool (each with its own seed): more of them
    average out the adaptation's own noise."""
    obs: ObsMode = "state"
    eval_episodes: int | None = None
    """K deterministic evaluation episodes per evaluation point (default: the budget's)."""
    concurrent_runs: int = 1
    """Runs trained and evaluated at the same time, as Ray Tune trials in placement groups of
    their own (on a cluster: as many as its CPUs allow). 1: one after another in this process."""
    max_failures: int = 2
    """With concurrent runs: retries of a run whose process or node died, each resuming from
    the run's last checkpoint."""
    extra: dict = field(default_factory=dict)
    """More TrainConfig fields for every run, overriding the budget's (tests and benchmarks)."""

    def __post_init__(self):
        for name, value, choice in (("budget", self.budget, Budget), ("task", self.task, TaskName)):
            if value not in options(choice):
                raise ConfigError(f"unknown {name} {value!r}: choose one of {', '.join(options(choice))}")
        if self.ablation is not None and self.ablation not in ABLATIONS:
            raise ConfigError(f"unknown ablation {self.ablation!r}: choose one of {', '.join(ABLATIONS)}")
        for method in self.methods:
            get_method(method)
        if not self.methods:
            raise ConfigError("methods is empty: name at least one (atla, at, sac-la, sac, ...)")
        if self.ablation is not None:
            needs, reads = (
                ("meta", "meta-learning") if self.ablation == "no-meta-buffer" else ("uses_language", "language")
            )
            unaffected = [m for m in self.methods if not getattr(get_method(m), needs)]
            if unaffected:
                raise ConfigError(
                    f"ablation {self.ablation} changes {reads}, which these methods do not use: "
                    f"{', '.join(unaffected)}; drop them from --methods"
                )
        for name in ("seeds", "eval_seeds", "concurrent_runs"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name.replace('_', ' ')} must be 1 or more, not {getattr(self, name)}")
        if self.rollout_workers < 0:
            raise ConfigError(f"rollout workers must be 0 (in-process) or more, not {self.rollout_workers}")
        if self.max_failures < 0:
            raise ConfigError(f"max failures must be 0 or more, not {self.max_failures}")


def _train_config(exp: ExperimentConfig, method: str, seed: int) -> TrainConfig:
    b = BUDGETS[exp.budget]
    fields = dict(
        task=exp.task,
        method=method,
        obs=exp.obs,
        iterations=b["iterations"],
        base_iterations=b["base_iterations"],
        episodes_per_collect=b["episodes_per_collect"],
        seed=seed,
        tools=exp.tools,
        reptile=ReptileConfig(
            use_meta_buffer=exp.ablation != "no-meta-buffer", base_init_transitions=b["base_init_transitions"]
        ),
        running_average=b["running_average"],
        language=ABLATION_LANGUAGE.get(exp.ablation, "text"),
        corpus_edits=CORPUS_EDITS.get(exp.ablation, ()),
    )
    return TrainConfig(**{**fields, **exp.extra})


def _run_name(method: str, ablation: str | None, seed: int) -> str:
    return f"{method}{'-' + ablation if ablation else ''}-seed{seed}"


def evaluate_runs(
    run_dirs: list[Path],
    protocol: AdaptationProtocol,
    out: Path,
    rollout_workers: int,
    progress: bool = True,
    again: bool = False,
) -> dict[str, Path]:
    """``atla-ms evaluate``: each run evaluated, one table, results.csv and plot. Each run's
    curves are kept under ``out/runs/<run>`` rather than in the run, so that evaluating with
    another protocol (an Alg. 2 variant, say) leaves the experiment's own record intact.
    Resumable: a run already adapted into ``out`` with this protocol from its present
    ``best.pt`` is read back, unless ``again``."""
    records = record_dirs(run_dirs, out / "runs")
    for run_dir, record in zip(run_dirs, records):
        if Path(record).resolve() == Path(run_dir).resolve():
            raise ConfigError(
                f"--out {out} would record over the evaluation of {run_dir} itself: choose another --out folder"
            )
    curves = []
    for number, (run_dir, record) in enumerate(zip(run_dirs, records), 1):
        recorded = None if again else recorded_evaluation(run_dir, record, protocol)
        where = f"[evaluate] run {number}/{len(run_dirs)} {run_dir}"
        if recorded is not None:
            print(f"{where}: adapted with this protocol already, read back from {record} (--again redoes it)")
            curves.extend(recorded)
        else:
            print(f"{where}: adapting", flush=True)
            curves.extend(evaluate_and_record(run_dir, protocol, rollout_workers, progress, record_dir=record))
    out.mkdir(parents=True, exist_ok=True)
    tasks = {Run.read_config(Path(d)).task for d in run_dirs}
    paper = paper_table(tasks.pop()) if len(tasks) == 1 else None  # the directions the questions take
    table = write_text_atomic(out / "table.md", markdown_table(curves))
    return {
        "table": table,
        "report": table,
        **write_aggregates(out, curves, paper),
        "results": write_results_csv(out / "results.csv", curves),
        "curves": plot_curves(out / "curves.png", curves),
        "training": run_dirs[0] / "metrics.csv",
    }


def record_dirs(run_dirs: list[Path], parent: Path) -> list[Path]:
    """One folder under ``parent`` per run, named after it; runs of the same name (the same
    method and seed of two experiments) are told apart by their position."""
    names = [Path(d).name for d in run_dirs]
    return [parent / (n if names.count(n) == 1 else f"{i}-{n}") for i, n in enumerate(names)]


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
        iterations=b["adapt_iterations"],
        episodes_per_iteration=b["adapt_episodes"],
        tools=exp.test_tools,
        eval_seeds=tuple(range(exp.eval_seeds)),
        eval_episodes=b["eval_episodes"] if exp.eval_episodes is None else exp.eval_episodes,
        eval_every=b["eval_every"],
    )


def _labelled(exp: ExperimentConfig, curves: list[Curve]) -> list[Curve]:
    """Each curve labelled from the config its run trained with (records written before
    curves carried their ablations are read back with the plain method's label)."""
    for c in curves:
        c.method = method_label(_train_config(exp, c.method.partition(" (")[0], c.train_seed))
    return curves


def run_experiment(exp: ExperimentConfig, report_dir: str | Path, progress: bool = True) -> dict[str, Path]:
    # Absolute: a Tune trial runs in a working directory of its own, perhaps on another node.
    report_dir = Path(report_dir).resolve()
    trials = experiment_trials(exp, report_dir)
    started = time.perf_counter()
    to_do = [t for t in trials if t.recorded_curves() is None]
    expected = None
    if progress and len(to_do) > 1:
        expected = estimate(to_do, exp.concurrent_runs)
        print(expected.line(), flush=True)
    if exp.concurrent_runs == 1:
        curves, clock = [], RunClock(len(trials), expected.per_run_s if expected else None)
        for trial in trials:
            run_started = time.perf_counter()
            curves.extend(trial.run(progress))
            print(clock.finished(trial.name, time.perf_counter() - run_started), flush=True)
    else:
        for t in trials:
            if t not in to_do:
                print(f"[experiment] {t.name}: trained and evaluated already, skipping")

        def partial_results(done: list[Curve]) -> None:
            write_results_csv(report_dir / "results.csv", _labelled(exp, done))

        if to_do:
            print(f"[experiment] {len(to_do)} run(s) on Ray Tune, up to {exp.concurrent_runs} at a time")
            with ray_session(RuntimeConfig(rollout_workers=exp.rollout_workers)):
                run_on_tune(to_do, report_dir / "tune", exp.concurrent_runs, exp.max_failures, partial_results, trials)
        curves = [c for t in trials for c in t.recorded_curves()]
    curves = _labelled(exp, curves)
    run_dirs = [t.run_dir for t in trials]
    return write_report(report_dir, exp, curves, run_dirs, trials[0].protocol, time.perf_counter() - started)


def write_report(
    report_dir: Path,
    exp: ExperimentConfig,
    curves: list[Curve],
    run_dirs: list[Path],
    protocol: AdaptationProtocol,
    session_s: float,
) -> dict[str, Path]:
    paths = {
        "results": write_results_csv(report_dir / "results.csv", curves),
        "curves": plot_curves(report_dir / "curves.png", curves, f"{exp.task}: adaptation to test tools"),
        "training": plot_training(report_dir / "training.png", run_dirs),
    }
    paper = paper_table(exp.task) if not exp.ablation else {}
    best, final, first, mean = (
        markdown_table(curves, metric, paper if metric == "best" else None)
        for metric in ("best", "final", "first", "mean")
    )
    paths["table"] = write_text_atomic(report_dir / "table.md", best)
    paths.update(write_aggregates(report_dir, curves, paper or None))
    evaluation = (
        f"{protocol.eval_episodes} deterministic evaluation episodes (mean action, the same {protocol.eval_episodes} "
        f"start states and descriptions per tool for every method and seed) before the first update, every "
        f"{protocol.eval_every} updates and after the last"
        if protocol.eval_episodes
        else "no evaluation episodes: metrics on the exploration returns (the first cut's protocol)"
    )
    timing = {d.name: json.loads((d / "timing.json").read_text()) for d in run_dirs if (d / "timing.json").exists()}
    params = {
        d.name: json.loads((d / "parameters.json").read_text()) for d in run_dirs if (d / "parameters.json").exists()
    }
    b = BUDGETS[exp.budget]
    episodes = b["iterations"] * b["base_iterations"] * b["episodes_per_collect"]
    total = sum(t.get("train_s", 0) + t.get("eval_s", 0) for t in timing.values())
    lines = [
        f"# {exp.task}: {', '.join(exp.methods)}{' (' + exp.ablation + ')' if exp.ablation else ''}",
        "",
        f"- budget `{exp.budget}`: {b['iterations']} meta iterations x B={b['base_iterations']} collections "
        f"x {b['episodes_per_collect']} episodes = {episodes} training episodes per run (multi-task methods: "
        f"the same number); adaptation B_nu={protocol.iterations} iterations "
        f"x {protocol.episodes_per_iteration} episodes per test tool",
        f"- seeds: {exp.seeds} training x {len(protocol.eval_seeds)} adaptation; observation: {exp.obs}; "
        f"rollout workers: {exp.rollout_workers}",
        f"- machine: {platform.node()}, {platform.machine()}, {os.cpu_count()} CPUs; wall time of all runs: "
        f"{total / 60:.1f} min (this invocation: {session_s / 60:.1f} min)",
        "- parameters: " + ", ".join(f"{k}: {v['total']}" for k, v in params.items()),
        f"- evaluation: {evaluation}; rewards in the paper's units (the envs' normalized_dense reward times "
        "its maximum); training used the normalized_dense reward",
        "",
        "## Aggregates over (test tool, training seed), 95% stratified-bootstrap intervals",
        "",
        paths["aggregates"].read_text(),
        "![intervals](intervals.png)",
        "",
        *(
            [
                "## The paper's questions (answer: by P(X > Y) on the paper's metric, against the paper's direction)",
                "",
                paths["questions"].read_text(),
            ]
            if "questions" in paths
            else []
        ),
        "## Highest reward reached during adaptation (the paper's metric), mean ± std over seeds",
        "",
        "Rows `paper: ...` are the paper's Table A3 for the same task (rgb observations, 1000 meta iterations).",
        "",
        best,
        "## Reward after the last update",
        "",
        final,
        "## Reward before any adaptation update (zero-shot: the trained policy, given the new tool's "
        "descriptions if it reads them)",
        "",
        first,
        "## Mean over the adaptation curve (area under it)",
        "",
        mean,
        "## Adaptation curves",
        "",
        "![adaptation curves](curves.png)",
        "",
        "## Training",
        "",
        "![training](training.png)",
        "",
        "Per-iteration figures: `results.csv`; runs: `runs/`.",
    ]
    write_text_atomic(report_dir / "report.md", "\n".join(lines) + "\n")
    paths["report"] = report_dir / "report.md"
    return paths
