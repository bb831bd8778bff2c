"""How long an experiment will take, said before it starts and updated as runs finish.

Before: two training iterations of the first pending run's config in a scratch folder, in
this process (the first one pays the start-up costs and is not counted), give the time of
one iteration and the transitions per second with learning, and a few deterministic
episodes after them the time of one evaluation episode. A run's adaptation is costed from
the protocol's episode counts: its exploration episodes at the training rate (each round
is followed by updates), its K evaluation episodes at each of the plan's points at the
evaluation rate (no updates; costing them at the training rate, as a first version did,
doubled the estimate of an rgb run). After each run, the expectation of the runs left,
scaled by how the runs done so far compared with theirs, predicts the rest.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

from atla_ms.eval.trial import Trial, trained_iterations
from atla_ms.learners.adaptation import EvaluationPlan
from atla_ms.learners.run import Run
from atla_ms.learners.trainer import start_trainer
from atla_ms.tasks import TASKS
from atla_ms.tools import tool_names

#: Deterministic episodes the warm-up times (a few seconds of state, about 10 s of rgb).
EVAL_EPISODES_TIMED = 4


@dataclass(frozen=True)
class Estimate:
    iteration_s: float
    """One training iteration, measured."""
    transitions_per_s: float
    """Collection and learning together, during that iteration."""
    train_s: float
    """Per run."""
    eval_s: float
    """Per run: exploration at the training rate, evaluation episodes at their own."""
    concurrent: int
    per_run_s: dict[str, tuple[float, float]]
    """Each run's expected training time (its iterations done already left out) and evaluation time."""
    eval_episode_s: float = 0.0
    """One deterministic evaluation episode, measured (0: the protocol has none)."""

    @property
    def runs(self) -> int:
        return len(self.per_run_s)

    @property
    def total_s(self) -> float:
        runs = [sum(parts) for parts in self.per_run_s.values()]
        return max(sum(runs) / self.concurrent, max(runs))

    def line(self) -> str:
        at_a_time = f"{self.concurrent} at a time" if self.concurrent > 1 else "one after another"
        return (
            f"[experiment] estimate from a warm-up iteration ({self.iteration_s:.1f} s, "
            f"{self.transitions_per_s:.0f} transitions/s with learning, {self.eval_episode_s:.2f} s per evaluation "
            "episode, in this process): per run about "
            f"{self.train_s / 60:.1f} min training + {self.eval_s / 60:.1f} min evaluation; "
            f"{self.runs} run(s), {at_a_time}: about {duration(self.total_s)}"
        )


def duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 3600:.1f} h" if seconds >= 5400 else f"{seconds / 60:.0f} min"


def estimate(trials: list[Trial], concurrent: int = 1) -> Estimate:
    """Measured on ``trials[0]``'s config; ``trials`` are the runs still to do."""
    trial = trials[0]
    config = replace(trial.config, iterations=2, save_buffers=False, checkpoint_every=10**6)
    with tempfile.TemporaryDirectory(prefix="atla-estimate-") as scratch:
        trainer = start_trainer(Run.create(config, Path(scratch) / "run", progress=False), progress=False)
        try:
            trainer.train(iterations=1)
            start, moved = time.perf_counter(), trainer.transitions
            trainer.train(iterations=2)
            iteration_s = time.perf_counter() - start
            rate = (trainer.transitions - moved) / iteration_s
            p = trial.protocol
            episode_s = 0.0
            if p.eval_episodes:  # any tool costs about the same: a training one is in the env already
                starts = EvaluationPlan(episodes=EVAL_EPISODES_TIMED).starts(trainer.run.tools[0])
                start = time.perf_counter()
                trainer.collector.evaluate(trainer.run.tools[0], starts)
                episode_s = (time.perf_counter() - start) / len(starts)
        finally:
            trainer.close()
    horizon = TASKS[trial.config.task][1].horizon
    tools = len(p.tools or tool_names("test"))
    explore, evaluate = episode_counts(p, trial.config.episodes_per_collect)
    eval_s = tools * len(p.eval_seeds) * (explore * horizon / rate + evaluate * episode_s)
    per_run = {
        t.name: (iteration_s * max(0, t.config.iterations - trained_iterations(t.run_dir)), eval_s) for t in trials
    }
    return Estimate(iteration_s, rate, iteration_s * trial.config.iterations, eval_s, concurrent, per_run, episode_s)


def episode_counts(protocol, run_episodes: int) -> tuple[int, int]:
    """Episodes one tool's adaptation runs: (the exploration rounds', K at each point of the
    evaluation plan). ``run_episodes``: the run's episodes per collection, which adaptation
    uses when the protocol's round is None (records of earlier versions)."""
    points = len(protocol.plan.points(protocol.iterations)) if protocol.eval_episodes else 0
    return protocol.iterations * protocol.round_episodes(run_episodes), points * protocol.eval_episodes


class RunClock:
    """Progress over the runs of an experiment: how many are done and about how long the rest
    will take. With the estimate's expected (training, evaluation) time per run, the rest is
    that expectation scaled by how the runs done so far compared with theirs: those that
    trained, once there is one (evaluation, measured in one process, is the less certain part:
    on rollout workers it may run faster or, where they contend for cores, slower, so a run
    that only had its evaluation left says little about the training runs); without it, the
    mean time of the runs that had work to do."""

    def __init__(self, total: int, expected_s: dict[str, tuple[float, float]] | None = None):
        self.total, self.done, self.worked = total, 0, []
        self.expected_s, self.names_done, self.scale = dict(expected_s or {}), set(), []

    def finished(self, name: str, seconds: float) -> str:
        self.done += 1
        self.names_done.add(name)
        if seconds > 0.5:  # a run read back from disk (milliseconds) says nothing about the rest
            self.worked.append(seconds)
            if name in self.expected_s and sum(self.expected_s[name]) > 0:
                self.scale.append((seconds, *self.expected_s[name]))
        left = self.total - self.done
        eta = ""
        if left and self.scale:
            trained = [s for s in self.scale if s[1] > 0] or self.scale
            ratio = sum(s[0] for s in trained) / sum(s[1] + s[2] for s in trained)
            rest = sum(sum(e) for n, e in self.expected_s.items() if n not in self.names_done)
            eta = f"; about {duration(ratio * rest)} left"
        elif left and self.worked:
            eta = f"; about {duration(left * sum(self.worked) / len(self.worked))} left"
        return f"[experiment] {self.done}/{self.total} runs done ({name}, {duration(seconds)}){eta}"
