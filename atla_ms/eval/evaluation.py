"""Evaluating trained runs with the adaptation protocol: load a run's checkpoint (best.pt unless
the protocol picks last.pt), adapt it to each test tool with its descriptions, and keep two
curves per tool: the exploration episodes' returns (the ones the adaptation learns from) and
deterministic evaluation points (K episodes with the mean action from fixed starts,
:class:`~atla_ms.learners.adaptation.EvaluationPlan`), on which the metrics are computed.
Adaptations run on Ray rollout workers and learner actors like training (one job per worker
at a time), or in this process with ``rollout_workers=0``.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

from tqdm import tqdm

from atla_ms.choices import CheckpointName
from atla_ms.errors import CheckpointError, ConfigError, EvaluationError
from atla_ms.eval.curves import Curve, curve_of
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.learners.adaptation import AdaptationResult
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.run import Run
from atla_ms.runtime.ray_adaptation import adapt_jobs
from atla_ms.tools import get_tool


def open_trained_run(run_dir: str | Path, checkpoint: CheckpointName = "best") -> Run:
    """A run to evaluate: its ``config.json`` and the presence of the ``checkpoint`` that
    adapts, nothing else (the replay buffers are not read)."""
    run_dir = Path(run_dir)
    try:
        run = Run.open(run_dir)
    except CheckpointError as exc:
        raise EvaluationError(str(exc)) from None
    if not run.checkpoint(checkpoint).is_file():
        raise EvaluationError(
            f"{run_dir} has no checkpoints/{checkpoint}.pt: train it first ('atla-ms train --run-dir {run_dir}')"
        )
    return run


def with_description_edits(run: Run, protocol: AdaptationProtocol) -> Run:
    """``run`` with the protocol's description edits (paper Fig. 5) applied to its table, and
    the adapted tools' descriptions cut to the protocol's count."""
    if run.table is None and protocol.descriptions is not None:
        raise EvaluationError(
            f"{run.run_dir}: {run.method.name} reads no descriptions, so --descriptions changes nothing: "
            "leave it out for this run"
        )
    if protocol.description_ablation is not None:
        try:
            run = run.with_corpus_edits(protocol.edits)
        except ConfigError as exc:
            raise EvaluationError(f"{run.run_dir}: {exc}") from None
    if protocol.descriptions is not None:
        run = replace(run, table=run.table.keeping_first(protocol.test_tools, protocol.descriptions))
    return run


def prior_replay(run: Run, options: AdaptationOptions):
    """The run's training replay where ``options`` read it (None where they do not); a run that
    saved none is refused, naming the options that need it, before any adaptation."""
    if not options.needs_prior:
        return None
    prior = run.saved_replay()
    if not len(prior):
        needing = [f.name for f in fields(options) if f.metadata.get("prior") and getattr(options, f.name)]
        raise EvaluationError(
            f"{run.run_dir} saved no training replay (trained with save_buffers off, or without a meta buffer), "
            f"which these adaptation options read ({', '.join(needing)}): drop them for this run"
        )
    return prior


def evaluate_run(
    run_dir: str | Path, protocol: AdaptationProtocol, progress: bool = True, rollout_workers: int = 0
) -> list[Curve]:
    """Adaptation curves of one run, one per (tool, evaluation seed), in that order.
    ``rollout_workers`` > 0 adapts on Ray with that many workers; 0 in this process."""
    if rollout_workers < 0:
        raise EvaluationError(f"rollout workers must be 0 (in-process) or more, not {rollout_workers}")
    tools = protocol.test_tools
    for name in tools:
        get_tool(name)  # an unknown tool fails here, before any work
    run = open_trained_run(run_dir, protocol.checkpoint)
    prior = prior_replay(run, protocol.options)
    run = with_description_edits(run, protocol)
    jobs = [(t, s) for t in tools for s in protocol.eval_seeds]
    with tqdm(total=len(jobs), desc=f"adapting {run.run_dir.name}", unit="tool", disable=not progress) as bar:

        def done(result: AdaptationResult) -> None:
            bar.update(1)
            bar.set_postfix(tool=result.tool, best=f"{result.best:.2f}")

        p = protocol
        trained = run.trained_sac_state(run.checkpoint(p.checkpoint))
        results = adapt_jobs(
            run, trained, jobs, iterations=p.iterations, episodes=p.episodes_per_iteration, plan=p.plan,
            options=p.options, prior=prior, workers=rollout_workers, on_done=done,
        )  # fmt: skip
    return [curve_of(run, r, protocol.ablations) for r in results]
