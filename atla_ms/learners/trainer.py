"""The training loop: meta-training (paper Alg. 1) and its multi-task twin for the baselines.

A :class:`Trainer` sequences a learner and a collector for one :class:`~.run.Run` and keeps
the run directory up to date: ``metrics.csv`` and TensorBoard (:mod:`.logger`),
``checkpoints/last.pt`` (+ buffers) and ``checkpoints/best.pt`` (the highest running-average
training return, or, with ``score_episodes``, the highest mean return of deterministic episodes
on the training tools). The learner and collector are local objects (:func:`start_trainer`) or
Ray actors behind the same methods (``atla_ms.runtime``); the loop is the same.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
import torch
from tqdm import tqdm

from atla_ms.learners.adaptation import EvaluationPlan
from atla_ms.learners.buffer_store import BufferStore
from atla_ms.learners.checkpoint import load_checkpoint, save_checkpoint
from atla_ms.learners.learner import Learner
from atla_ms.learners.logger import RunLogger
from atla_ms.learners.rollout import draw_seed
from atla_ms.learners.run import Run


class Trainer:
    def __init__(self, run: Run, learner, collector, logger: RunLogger, progress: bool = True):
        self.run, self.learner, self.collector, self.logger = run, learner, collector, logger
        self.progress = progress
        self.rng = np.random.default_rng(run.config.seed)
        self.iteration = self.episodes = self.transitions = 0
        self.recent: dict[str, deque[float]] = {}
        """Each training tool's latest returns; the best checkpoint weighs every tool equally."""
        self.best = -float("inf")
        self.buffer_manifest: dict | None = None
        """The replay-buffer manifest in the last ``last.pt`` (what the next save extends)."""

    # --- Alg. 1: one meta iteration ----------------------------------------------------------

    def meta_iteration(self) -> dict:
        learner, config = self.learner, self.run.config
        tool = str(self.rng.choice(self.run.tools))
        learner.begin_tool()  # a fresh base buffer, seeded from the meta buffer
        episodes, metrics, t_collect, t_update = [], {}, 0.0, 0.0
        for m in range(config.reptile.meta_updates):
            learner.begin_adaptation()  # theta' <- theta
            for _ in range(config.base_iterations):
                if m == 0:  # experiences are collected only at the first meta update
                    start = time.perf_counter()
                    new = self.receive(self.submit(tool))
                    t_collect += time.perf_counter() - start
                    learner.add_episodes(new)
                    episodes += new
                start = time.perf_counter()
                metrics = learner.base_update()
                t_update += time.perf_counter() - start
            metrics.update(learner.meta_update())  # theta <- theta + step toward theta'
        learner.end_tool()  # this tool's episodes join the meta buffer
        return self._row(tool, episodes, t_collect, t_update, metrics)

    # --- the baselines: as many collection rounds as one meta iteration -----------------------

    def multitask_iteration(self) -> dict:
        rounds, overlap = self.run.config.base_iterations, self.run.config.overlap_collection
        tools = [str(self.rng.choice(self.run.tools))]
        pending = self.submit(tools[-1])
        episodes, metrics, t_collect, t_update = [], {}, 0.0, 0.0
        for r in range(rounds):
            start = time.perf_counter()
            new = self.receive(pending)
            t_collect += time.perf_counter() - start
            episodes += new
            if r + 1 < rounds:
                tools.append(str(self.rng.choice(self.run.tools)))
                if overlap:  # the next round collects while the learner updates on this one
                    pending = self.submit(tools[-1])
            start = time.perf_counter()
            metrics = self.learner.add_and_update(new)
            t_update += time.perf_counter() - start
            if r + 1 < rounds and not overlap:
                pending = self.submit(tools[-1])
        return self._row("+".join(tools), episodes, t_collect, t_update, metrics)

    # --- the run ---------------------------------------------------------------------------

    def train(self, iterations: int | None = None) -> None:
        """Train until ``iterations`` (default: the config's), logging and checkpointing."""
        total = iterations or self.run.config.iterations
        step = self.meta_iteration if self.run.method.meta else self.multitask_iteration
        desc = f"{self.run.method.name} {self.run.config.task}"
        bar = tqdm(total=total, initial=self.iteration, desc=desc, unit="iter", disable=not self.progress)
        started, updates_at_start = time.perf_counter(), self.learner.updates
        with bar:
            while self.iteration < total:
                row = step()
                self.iteration += 1
                running = self.running_return()
                row.update(
                    iteration=self.iteration,
                    episodes=self.episodes,
                    transitions=self.transitions,
                    updates=self.learner.updates,
                    **{"train/running_return": running},
                )
                score = running
                if self.run.config.score_episodes:
                    score = self.deterministic_score(total)  # None between scoring iterations
                    if score is not None:
                        row["train/checkpoint_score"] = score
                self.logger.log(row)
                if score is not None and score > self.best:
                    self.best = score
                    self.save(self.run.best_checkpoint)
                if self.iteration % self.run.config.checkpoint_every == 0 or self.iteration == total:
                    self.save(self.run.last_checkpoint)
                bar.update(1)
                rate = (row["updates"] - updates_at_start) / (time.perf_counter() - started)
                bar.set_postfix(
                    ret=f"{row['train/episode_return']:.2f}",
                    avg=f"{running:.2f}",
                    episodes=self.episodes,
                    upd_s=f"{rate:.1f}",
                )

    # --- collection ------------------------------------------------------------------------

    def submit(self, tool: str):
        """Start a collection with the current weights (each request draws its seed here)."""
        return self.collector.submit(tool, self.run.config.episodes_per_collect, draw_seed(self.rng))

    def receive(self, pending) -> list:
        """Wait for a submitted collection and count what it delivered."""
        episodes = pending.result()
        for e in episodes:
            self.recent.setdefault(e.tool, deque(maxlen=self.run.config.running_average)).append(e.episode_return)
            self.episodes += 1
            self.transitions += len(e)
        return episodes

    def deterministic_score(self, total: int) -> float | None:
        """What best.pt is kept by when the config sets ``score_episodes`` (otherwise the
        running return): every ``score_every`` iterations and at the last (None between), the
        mean return of the policy's deterministic episodes on each training tool, from the
        evaluation protocol's common starts (every tool weighed the same, as in the running
        return)."""
        config = self.run.config
        if self.iteration % config.score_every and self.iteration != total:
            return None
        plan = EvaluationPlan(episodes=config.score_episodes)
        per_tool = [[r for r, _ in self.collector.evaluate(t, plan.starts(t))] for t in self.run.tools]
        return float(np.mean([np.mean(returns) for returns in per_tool]))

    def running_return(self) -> float:
        """The mean over training tools of each tool's running-average return: a meta method
        sees 2-3 tools in a few iterations, a baseline 10, and an unweighted window over
        episodes would favour whichever tools were easy lately."""
        return float(np.mean([np.mean(returns) for returns in self.recent.values()]))

    @staticmethod
    def _row(tool: str, episodes: list, t_collect: float, t_update: float, metrics: dict) -> dict:
        return {
            "tool": tool,
            "train/episode_return": float(np.mean([e.episode_return for e in episodes])),
            "train/success": float(np.mean([e.info["success"] for e in episodes])),
            "time/collect_s": t_collect,
            "time/update_s": t_update,
            **metrics,
        }

    # --- checkpoints -------------------------------------------------------------------------

    def state(self) -> dict:
        counters = {"iteration": self.iteration, "episodes": self.episodes, "transitions": self.transitions}
        return {
            "identity": self.run.identity,
            "config": self.run.config.to_dict(),
            "learner": self.learner.state(),
            "rng": {"numpy": self.rng.bit_generator.state},
            "counters": {**counters, "best": self.best, "recent": {t: list(r) for t, r in self.recent.items()}},
        }

    def save(self, path) -> None:
        """A checkpoint; ``last.pt`` also carries the replay buffer's manifest, so that its
        atomic rename commits the model and the buffer segments it names together."""
        state = self.state()
        with_buffer = path == self.run.last_checkpoint and self.run.config.save_buffers
        if with_buffer:
            state["buffer"] = self.buffer_manifest = self.learner.save_buffer(
                self.run.buffer_path, self.buffer_manifest
            )
        save_checkpoint(path, state)
        if with_buffer:
            self.learner.commit_buffer(self.run.buffer_path, self.buffer_manifest)

    def load_state(self, state: dict) -> None:
        """Continue from a checkpoint's state (and the buffers saved beside last.pt)."""
        self.learner.load_state(state["learner"])
        self.rng.bit_generator.state = state["rng"]["numpy"]
        c = state["counters"]
        self.iteration, self.episodes, self.transitions, self.best = (
            c["iteration"],
            c["episodes"],
            c["transitions"],
            c["best"],
        )
        if isinstance(c["recent"], dict):
            for tool, returns in c["recent"].items():
                self.recent[tool] = deque(returns, maxlen=self.run.config.running_average)
        else:  # the first cut kept one window over all tools: the average, and its best, start afresh
            self.best = -float("inf")
        if state.get("buffer") is not None:
            self.buffer_manifest = state["buffer"]
            self.learner.load_buffer(self.run.buffer_path, self.buffer_manifest)
        elif (committed := BufferStore(self.run.buffer_path).manifest()) is not None:  # before last.pt named it
            self.buffer_manifest = committed
            self.learner.load_buffer(self.run.buffer_path, committed)
        elif self.run.legacy_buffer_path.is_file():  # a first-cut run
            self.learner.load_buffer(self.run.legacy_buffer_path)

    def close(self) -> None:
        self.logger.close()
        self.collector.close()


def start_trainer(run: Run, runtime=None, resume: bool = False, progress: bool = True) -> Trainer:
    """A trainer for ``run``: in this process (``runtime`` None: a local learner and
    collector, torch set to the config's threads), or on Ray (``runtime.start(run)`` gives
    the learner actor and rollout workers). ``resume`` continues from ``last.pt``."""
    state = load_checkpoint(run.last_checkpoint, expect=run.identity) if resume else None
    if runtime is None:
        torch.set_num_threads(run.config.torch_threads)  # this process is the learner
        spec = run.learner_spec()
        learner = Learner(spec, spec.training_mode)
        env = run.collection_env(run.tools)
        collector = run.collector(env, learner.sac)
    else:
        learner, collector = runtime.start(run)
    # A fresh start keeps no rows: an attempt that died before its first checkpoint left some.
    logger = RunLogger(run.run_dir, keep_until=0 if state is None else state["counters"]["iteration"])
    trainer = Trainer(run, learner, collector, logger, progress)
    if state is not None:
        trainer.load_state(state)
    return trainer
