"""One trial of an experiment: a (method, seed) run trained to its budget and evaluated with
the adaptation protocol. Whatever runs it (the sequential driver, or a Ray Tune trial on a
cluster) calls :meth:`Trial.run`, which picks up where the run directory stands: a finished
training is not repeated, an interrupted one resumes from ``last.pt``, and an evaluation
already recorded for the same protocol is read back. So a trial that is retried after its
process or node died continues from its last checkpoint, and its results exist once, in its
``eval.json``.
"""

from __future__ import annotations

import json
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

from atla_ms.atomic import write_text_atomic
from atla_ms.eval.curves import Curve
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.eval.records import (
    adapted_from,
    add_time,
    evaluate_and_record,
    read_record,
    timing,
    update_timing,
    why_not_read,
)
from atla_ms.learners.config import TrainConfig
from atla_ms.learners.logger import read_metrics
from atla_ms.learners.run import Run, checkpoint_path
from atla_ms.learners.trainer import start_trainer
from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig, ray_session


def trained_iterations(run_dir: Path) -> int:
    """The last iteration in ``metrics.csv`` (0 when there is none)."""
    rows = read_metrics(run_dir)
    return int(rows[-1]["iteration"]) if rows else 0


def finished_training(run_dir: Path, iterations: int) -> bool:
    """Trained to ``iterations``: ``parameters.json`` is written once training has returned (a
    run that died after logging its last row but before its last checkpoint is not done)."""
    return (
        (run_dir / "parameters.json").is_file()
        and checkpoint_path(run_dir, "best").is_file()
        and trained_iterations(run_dir) >= iterations
    )


def _note_resume(run_dir: Path, iteration: int) -> None:
    update_timing(run_dir, resumed_from=[*timing(run_dir).get("resumed_from", []), iteration])


def note_attempt(run_dir: Path, node: str) -> int:
    """Record that an attempt at this run started on ``node``; returns its number."""
    attempts = [*timing(run_dir).get("attempts", []), {"node": node, "start": time.time(), "end": None}]
    update_timing(run_dir, attempts=attempts)
    return len(attempts) - 1


def end_attempt(run_dir: Path, number: int) -> None:
    attempts = timing(run_dir)["attempts"]
    attempts[number]["end"] = time.time()
    update_timing(run_dir, attempts=attempts)


def train_run(config: TrainConfig, run_dir: Path, rollout_workers: int, progress: bool = True) -> None:
    """Train one run to its budget, resuming it from ``last.pt`` if it was interrupted."""
    runtime, session = None, nullcontext()
    if rollout_workers > 0:
        runtime = RayRuntime(RuntimeConfig(rollout_workers=rollout_workers))
        session = ray_session(runtime.config)
    start = time.perf_counter()
    resume = checkpoint_path(run_dir, "last").is_file()
    (run_dir / "parameters.json").unlink(missing_ok=True)  # "done" only once this call returns
    run = Run.open(run_dir, progress) if resume else Run.create(config, run_dir, progress)
    with session:
        trainer = start_trainer(run, runtime, resume=resume, progress=progress)
        if resume:
            _note_resume(run_dir, trainer.iteration)  # the checkpoint's, not the log's last row
        try:
            trainer.train(iterations=config.iterations)  # the budget asked for now, also on resume
            write_text_atomic(run_dir / "parameters.json", json.dumps(trainer.learner.parameter_counts()))
        finally:
            trainer.close()
    add_time(run_dir, "train_s", time.perf_counter() - start)


@dataclass(frozen=True)
class Trial:
    """Picklable: it travels to the Ray Tune trial that runs it."""

    name: str
    run_dir: Path
    config: TrainConfig
    protocol: AdaptationProtocol
    rollout_workers: int
    """0: train and adapt in the trial's own process; otherwise on that many rollout actors."""

    def recorded_curves(self) -> list[Curve] | None:
        """The evaluation on disk, if training is done and it was made with this protocol from
        the run's present checkpoint and descriptions (:func:`~atla_ms.eval.records.read_record`)."""
        if not finished_training(self.run_dir, self.config.iterations):
            return None
        return read_record(self.run_dir, self.run_dir, self.protocol)

    def why_not_recorded(self) -> str:
        """Why :meth:`recorded_curves` is None, in a few words."""
        if not finished_training(self.run_dir, self.config.iterations):
            return "training not finished"
        return why_not_read(self.run_dir, self.run_dir, self.protocol)

    def run(self, progress: bool = True, say=print) -> list[Curve]:
        if finished_training(self.run_dir, self.config.iterations):
            say(f"[experiment] {self.name}: trained already, skipping")
        else:
            say(f"[experiment] training {self.name} ({self.config.iterations} iterations)")
            train_run(self.config, self.run_dir, self.rollout_workers, progress)
        curves = read_record(self.run_dir, self.run_dir, self.protocol)
        if curves is not None:
            say(f"[experiment] {self.name}: evaluated already, skipping")
            return curves
        say(f"[experiment] adapting {self.name} to {len(self.protocol.tools or ()) or 'the test'} tools")
        source = adapted_from(self.run_dir, self.protocol)
        return evaluate_and_record(self.run_dir, self.protocol, self.rollout_workers, progress, self.run_dir, source)

    def bundles(self, runtime: RuntimeConfig = RuntimeConfig()) -> list[dict[str, float]]:
        """The trial's placement group: one CPU for its driver (the trainer, and the learner
        actor, which reserves none), one bundle per rollout actor."""
        return [{"CPU": 1.0}] + [{"CPU": runtime.worker_cpus} for _ in range(self.rollout_workers)]
