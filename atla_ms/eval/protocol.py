"""The adaptation protocol (paper Sec. 5, Alg. 2) as an interface: given a run directory,
load its best checkpoint, adapt to each test tool with its descriptions for B_nu iterations,
and record two curves per tool: the exploration episodes' returns (stochastic, the ones the
adaptation learns from: the first cut's only curve) and deterministic evaluation points
(K episodes with the mean action from fixed starts, see
:class:`~atla_ms.learners.adaptation.EvaluationPlan`), on which the metrics are computed.
The adaptations run on Ray rollout workers and learner actors like training (one job per
worker at a time), or in this process with ``rollout_workers=0``.

Rewards are reported in the paper's units: the envs return ManiSkill's ``normalized_dense``
reward (the paper's reward divided by its maximum: 1, 0.6, 0.7, 0.7 for push, lift, sweep,
hammer), which training uses as it is; curves are multiplied back by that maximum.
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import CheckpointError, ConfigError, EvaluationError
from atla_ms.eval.statistics import Scores
from atla_ms.language.corpus import Corpus
from atla_ms.learners.adaptation import METRICS, AdaptationResult, EvaluationPlan, RewardCurve, adapt
from atla_ms.learners.config import CORPUS_EDITS, TrainConfig, trained_ablations
from atla_ms.learners.learner import AdaptationOptions
from atla_ms.learners.rollout import make_collection_env
from atla_ms.learners.run import Run
from atla_ms.runtime.ray_adaptation import RayAdaptation
from atla_ms.runtime.ray_runtime import RuntimeConfig, ray_session
from atla_ms.tasks import TASKS
from atla_ms.tools import get_tool, tool_names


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
    eval_episodes: int = 40
    """K: deterministic evaluation episodes per evaluation point (0: none, the first cut's protocol)."""
    eval_every: int = 5
    """Evaluate before the first update, after every this many updates and after the last."""
    eval_set: int = 0
    """Which fixed sample of K start states and description draws per tool."""
    fresh_optimizers: bool = False
    """Alg. 2 variant: Adam moments afresh at the start of each adaptation."""
    warmup_transitions: int = 0
    """Alg. 2 variant: no update until the new tool's buffer holds this many transitions."""
    adapt_lr: float | None = None
    """Alg. 2 variant: the base learning rate while adapting (None: the run's)."""
    critic_first_transitions: int = 0
    """Alg. 2 variant: the actor head waits until the new tool's buffer holds this many
    transitions, while the critic learns."""
    critic_anchor: float = 0.0
    """Alg. 2 variant: weight of an L2 pull of the critic side towards the trained weights."""
    description_ablation: str | None = None
    """One of :data:`~atla_ms.learners.config.CORPUS_EDITS`, applied to the trained run's
    descriptions while it adapts; its curves are labelled ``METHOD (ABLATION)``, after any
    ablation the run was trained with (:func:`method_label`)."""

    def __post_init__(self):
        if self.iterations < 1:
            raise EvaluationError(f"adaptation iterations must be 1 or more, not {self.iterations}")
        if self.episodes_per_iteration is not None and self.episodes_per_iteration < 1:
            raise EvaluationError(f"episodes per iteration must be 1 or more, not {self.episodes_per_iteration}")
        if not self.eval_seeds:
            raise EvaluationError("eval seeds must be 1 or more")
        if self.eval_set < 0 or self.warmup_transitions < 0 or self.critic_first_transitions < 0:
            raise EvaluationError(
                "eval set, warm-up and critic-first transitions must be 0 or more, "
                f"not {self.eval_set} / {self.warmup_transitions} / {self.critic_first_transitions}"
            )
        if self.description_ablation is not None:
            if self.description_ablation not in CORPUS_EDITS:
                choices = ", ".join(CORPUS_EDITS)
                raise EvaluationError(
                    f"unknown description ablation {self.description_ablation!r}: choose one of {choices}"
                )
            edited = sorted({e.tool for e in CORPUS_EDITS[self.description_ablation]})
            if sorted(self.tools or ()) != edited:
                raise EvaluationError(
                    f"the {self.description_ablation} ablation edits {', '.join(edited)} alone: adapt only that tool "
                    f"(--tools {','.join(edited)}); the other tools' curves would be the method's own"
                )
        if not (math.isfinite(self.critic_anchor) and self.critic_anchor >= 0):
            raise EvaluationError(f"the critic anchor's weight must be 0 or more, not {self.critic_anchor}")
        if self.adapt_lr is not None and not self.adapt_lr > 0:
            raise EvaluationError(f"the adaptation learning rate must be > 0, not {self.adapt_lr}")
        if self.eval_episodes < 0 or self.eval_every < 1:
            raise EvaluationError(
                "eval episodes must be 0 or more and eval every 1 or more, "
                f"not {self.eval_episodes} / {self.eval_every}"
            )

    @property
    def plan(self) -> EvaluationPlan:
        return EvaluationPlan(self.eval_episodes, self.eval_every, self.eval_set)

    @property
    def options(self) -> AdaptationOptions:
        return AdaptationOptions(
            self.fresh_optimizers,
            self.warmup_transitions,
            self.adapt_lr,
            self.critic_first_transitions,
            self.critic_anchor,
        )


@dataclass
class Curve(RewardCurve):
    method: str
    train_seed: int
    eval_seed: int
    tool: str
    returns: list[float]
    """Exploration returns per adaptation iteration, in the paper's units."""
    successes: list[float] = field(default_factory=list)
    eval_updates: list[int] = field(default_factory=list)
    eval_returns: list[float] = field(default_factory=list)
    """Deterministic evaluation returns after ``eval_updates`` updates, in the paper's units."""
    eval_successes: list[float] = field(default_factory=list)


def paper_units(task: str) -> float:
    """What turns a return of the envs' ``normalized_dense`` reward into the paper's units."""
    return TASKS[task][1].max_reward


#: Protocol fields added after the first cut, with the value each had in effect before it existed.
PROTOCOL_FIELDS_ADDED = {
    "eval_episodes": 0,
    "eval_every": 2,
    "eval_set": 0,
    "fresh_optimizers": False,
    "warmup_transitions": 0,
    "adapt_lr": None,
    "critic_first_transitions": 0,
    "critic_anchor": 0.0,
    "description_ablation": None,
}


def _comparable(protocol: dict) -> dict:
    """A protocol as JSON, fields added later filled with the value in effect before them, and
    the evaluation schedule dropped where there are no evaluation episodes (it means nothing)."""
    out = {**PROTOCOL_FIELDS_ADDED, **json.loads(json.dumps(protocol))}
    if not out["eval_episodes"]:
        out.pop("eval_every"), out.pop("eval_set")
    return out


def adapted_from(run_dir: str | Path, protocol: AdaptationProtocol) -> dict | None:
    """What a run's curves were adapted from besides the protocol (None while the run has no
    ``best.pt``): the checkpoint's path, size and modification time, the descriptions'
    digest and the ablation's edits. A retrained checkpoint, a description added or an
    edit changed makes a stored evaluation stale, so it is not read back."""
    best = Path(run_dir).resolve() / "checkpoints" / "best.pt"
    if not best.is_file():
        return None
    stat = best.stat()
    edits = CORPUS_EDITS.get(protocol.description_ablation, ())
    return {
        "best_pt": str(best),
        "size": stat.st_size,
        "mtime_ns": stat.st_mtime_ns,
        "corpus": Corpus.load().digest(),
        "edits": [asdict(e) for e in edits],
    }


def open_trained_run(run_dir: str | Path) -> Run:
    """A run to evaluate: its ``config.json`` and the presence of ``best.pt``, nothing else
    (neither ``last.pt`` nor the replay buffers are read)."""
    run_dir = Path(run_dir)
    try:
        run = Run.open(run_dir)
    except CheckpointError as exc:
        raise EvaluationError(str(exc)) from None
    if not run.best_checkpoint.is_file():
        raise EvaluationError(
            f"{run_dir} has no checkpoints/best.pt: train it first ('atla-ms train --run-dir {run_dir}')"
        )
    return run


def evaluate_run(
    run_dir: str | Path,
    protocol: AdaptationProtocol = AdaptationProtocol(),
    progress: bool = True,
    rollout_workers: int = 0,
) -> list[Curve]:
    """Adaptation curves of one run, one per (tool, evaluation seed), in that order.
    ``rollout_workers`` > 0 adapts on Ray with that many workers; 0 in this process."""
    if rollout_workers < 0:
        raise EvaluationError(f"rollout workers must be 0 (in-process) or more, not {rollout_workers}")
    tools = list(protocol.tools or tool_names("test"))
    for name in tools:
        get_tool(name)  # an unknown tool fails here, before any work
    run = open_trained_run(run_dir)
    ablation = protocol.description_ablation
    if ablation is not None:
        try:
            run = run.with_corpus_edits(CORPUS_EDITS[ablation])
        except ConfigError as exc:
            raise EvaluationError(f"{run_dir}: {exc}") from None
    sac_state = run.trained_sac_state()
    jobs = [(t, s) for t in tools for s in protocol.eval_seeds]
    with tqdm(total=len(jobs), desc=f"adapting {run.run_dir.name}", unit="tool", disable=not progress) as bar:

        def done(result: AdaptationResult) -> None:
            bar.update(1)
            bar.set_postfix(tool=result.tool, best=f"{result.best:.2f}")

        if rollout_workers > 0:
            results = _adapt_on_ray(run, sac_state, jobs, protocol, rollout_workers, done)
        else:
            results = _adapt_here(run, sac_state, jobs, protocol, done)
    return [curve_of(run, r, () if ablation is None else (ablation,)) for r in results]


def method_label(config: TrainConfig, adapted_with: tuple[str, ...] = ()) -> str:
    """The label of a run's curves in reports: its method and the ablations it was trained
    (or, ``adapted_with``, adapted) with, ``atla (no-meta-buffer, crowbar-single-sentence)``,
    so that an ablated run evaluated beside its plain method is never pooled with it."""
    ablations = list(dict.fromkeys([*trained_ablations(config), *adapted_with]))
    return config.method + (f" ({', '.join(ablations)})" if ablations else "")


def curve_of(run: Run, result: AdaptationResult, adapted_with: tuple[str, ...] = ()) -> Curve:
    """One adaptation's curve as reports keep it: in the paper's units, labelled by
    :func:`method_label`."""
    scale = paper_units(run.config.task)
    return Curve(
        method_label(run.config, adapted_with),
        run.config.seed,
        result.seed,
        result.tool,
        [x * scale for x in result.returns],
        result.successes,
        result.eval_updates,
        [x * scale for x in result.eval_returns],
        result.eval_successes,
    )


def _adapt_here(run: Run, sac_state: dict, jobs: list, protocol: AdaptationProtocol, done) -> list[AdaptationResult]:
    env = make_collection_env(run.config.task, run.config.obs, [jobs[0][0]], run.config.sim_freq)
    try:
        results = []
        for tool, seed in jobs:
            episodes = protocol.episodes_per_iteration
            results.append(
                adapt(
                    run,
                    sac_state,
                    tool,
                    env,
                    protocol.iterations,
                    episodes,
                    seed,
                    plan=protocol.plan,
                    options=protocol.options,
                )
            )
            done(results[-1])
        return results
    finally:
        env.close()


def _adapt_on_ray(run: Run, sac_state: dict, jobs: list, protocol: AdaptationProtocol, workers: int, done) -> list:
    config = RuntimeConfig(rollout_workers=min(workers, len(jobs)))
    with ray_session(config):
        adaptation = RayAdaptation(run, config)
        try:
            episodes = protocol.episodes_per_iteration
            return adaptation.run(
                sac_state,
                jobs,
                protocol.iterations,
                episodes,
                on_done=done,
                plan=protocol.plan,
                options=protocol.options,
            )
        finally:
            adaptation.close()


def log_curves(run_dir: Path, curves: list[Curve]) -> Path:
    """The adaptation curves as TensorBoard scalars under ``run_dir/tb/eval`` (an experiment's
    run, beside its training logs, or the folder ``atla-ms evaluate`` records a run in), means
    over evaluation seeds: ``eval/<tool>/return`` per evaluation point (step: updates done),
    ``explore/<tool>/return`` per adaptation iteration, and the mean over tools of the best and
    final rewards. A new evaluation replaces the last one's events."""
    directory = Path(run_dir) / "tb" / "eval"
    shutil.rmtree(directory, ignore_errors=True)
    writer = SummaryWriter(str(directory))
    try:
        for tool in dict.fromkeys(c.tool for c in curves):
            same = [c for c in curves if c.tool == tool]
            for i, value in enumerate(np.mean([c.returns for c in same], axis=0)):
                writer.add_scalar(f"explore/{tool}/return", float(value), i + 1)
            if same[0].eval_returns:
                for updates, value in zip(same[0].eval_updates, np.mean([c.eval_returns for c in same], axis=0)):
                    writer.add_scalar(f"eval/{tool}/return", float(value), updates)
        writer.add_scalar("eval/mean_best", float(np.mean([c.best for c in curves])), 0)
        writer.add_scalar("eval/mean_final", float(np.mean([c.final for c in curves])), 0)
    finally:
        writer.close()
    return directory


def save_curves(path: Path, curves: list[Curve], protocol: AdaptationProtocol, source: dict | None = None) -> Path:
    """``source``: what the curves were adapted from (:func:`adapted_from`)."""
    data = {"protocol": asdict(protocol), "units": "paper", "curves": [asdict(c) for c in curves]}
    if source is not None:
        data["adapted_from"] = source
    return write_text_atomic(path, json.dumps(data, indent=1))


def load_curves(
    path: Path, protocol: AdaptationProtocol | None = None, source: dict | None = None
) -> list[Curve] | None:
    """Cached curves, or None when absent, made with another protocol or (if ``source`` is
    given) adapted from anything else (:func:`adapted_from`). A protocol field the file does not have was not
    there yet when it was written: it counts with the value that was in effect then."""
    if not path.is_file():
        return None
    data = json.loads(path.read_text())
    if data.get("units") != "paper":  # the first cut stored the envs' normalised rewards
        return None
    if protocol is not None and _comparable(data["protocol"]) != _comparable(asdict(protocol)):
        return None
    if source is not None and data.get("adapted_from") != source:
        return None
    return [Curve(**c) for c in data["curves"]]


def summarize(curves: list[Curve]) -> dict[tuple[str, str], dict[str, float]]:
    """(method, tool) -> mean/std over seeds of each metric (:data:`METRICS`)."""
    groups: dict[tuple[str, str], list[Curve]] = {}
    for c in curves:
        groups.setdefault((c.method, c.tool), []).append(c)
    out = {}
    for key, cs in groups.items():
        out[key] = {"n": len(cs)}
        for metric in METRICS:
            values = np.array([getattr(c, metric) for c in cs])
            out[key].update({f"{metric}_mean": float(values.mean()), f"{metric}_std": float(values.std())})
    return out


def scores(curves: list[Curve], method: str, metric: str) -> Scores:
    """(tool, train seed) -> ``metric``, averaged over evaluation seeds."""
    grouped: dict[tuple[str, int], list[float]] = {}
    for c in curves:
        if c.method == method:
            grouped.setdefault((c.tool, c.train_seed), []).append(getattr(c, metric))
    return {key: float(np.mean(v)) for key, v in grouped.items()}
