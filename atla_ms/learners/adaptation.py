"""Test-time adaptation (paper Alg. 2): from a trained SAC, B_nu rounds of collect + update on
one unseen tool, with its descriptions, a fresh base buffer and no meta samples.

One loop, :func:`run_adaptation`, serves both drivers: here it gets an in-process
:class:`~atla_ms.learners.learner.Learner` in ADAPTING mode and a collector; on Ray it gets a
learner actor and rollout workers with the same methods (:mod:`atla_ms.runtime.ray_adaptation`). So both
paths update the same way, and with one worker they collect the same episodes.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch

from atla_ms.learners.learner import Learner, Mode
from atla_ms.learners.rollout import LocalCollector, draw_seed
from atla_ms.learners.run import Run
from atla_ms.learners.sac import SAC, SACConfig


class RewardCurve:
    """Mixin for anything with per-iteration ``returns``: the two numbers reports use."""

    returns: list[float]

    @property
    def best(self) -> float:
        """The paper's metric: the highest reward reached during adaptation."""
        return max(self.returns)

    @property
    def final(self) -> float:
        return self.returns[-1]

    @property
    def first(self) -> float:
        """Before any adaptation update: the trained policy given the new tool's descriptions."""
        return self.returns[0]


@dataclass
class AdaptationResult(RewardCurve):
    tool: str
    seed: int
    returns: list[float]
    """Mean episode return at each adaptation iteration (before that iteration's update)."""
    successes: list[float]
    transitions: int = 0
    sac_state: dict | None = field(default=None, repr=False)
    """The adapted SAC's state, when asked for (``keep_state``)."""


def run_adaptation(
    learner, collector, tool: str, iterations: int, episodes: int, seed: int, keep_state: bool = False
) -> AdaptationResult:
    """Alg. 2's loop over an adapting learner and a collector. The reward of an iteration is
    that of the episodes collected before its update."""
    rng = np.random.default_rng(seed)
    returns, successes, transitions = [], [], 0
    for _ in range(iterations):
        collected = collector.collect(tool, episodes, draw_seed(rng))
        returns.append(float(np.mean([e.episode_return for e in collected])))
        successes.append(float(np.mean([e.info["success"] for e in collected])))
        transitions += sum(len(e) for e in collected)
        learner.add_and_update(collected)
    sac_state = learner.state()["sac"] if keep_state else None
    return AdaptationResult(tool, seed, returns, successes, transitions, sac_state)


@contextmanager
def torch_threads(n: int):
    """torch's intra-op threads set to ``n`` for a piece of work, and restored afterwards
    (in-process adaptation computes as the run's learner did, without changing its caller)."""
    previous = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def sac_from_state(run: Run, sac_state: dict) -> SAC:
    """A SAC of ``run``'s shapes holding ``sac_state`` (to act, record or save)."""
    sac = SAC(run.spec, run.action_dim, run.embeddings, SACConfig(**sac_state["config"]))
    sac.load_state_dict(sac_state)
    return sac


def adapt(
    run: Run,
    sac_state: dict,
    tool: str,
    env,
    iterations: int = 10,
    episodes: int | None = None,
    seed: int = 0,
    keep_state: bool = False,
) -> AdaptationResult:
    """Alg. 2 in this process on ``env`` (a collection env of the run's task): a fresh
    adapting learner from ``sac_state``, which stays untouched."""
    with torch_threads(run.config.torch_threads):
        learner = Learner(run.learner_spec(seed), Mode.ADAPTING, sac_state)
        collector = LocalCollector(env, run.spec, learner.sac.policy, learner.sac.embeddings, run.table)
        episodes = episodes or run.config.episodes_per_collect
        return run_adaptation(learner, collector, tool, iterations, episodes, seed, keep_state)
