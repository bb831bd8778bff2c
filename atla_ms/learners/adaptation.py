"""Test-time adaptation (paper Alg. 2): from a trained SAC, B_nu rounds of collect + update on
one unseen tool, with its descriptions, a fresh base buffer and no meta samples.

One loop, :func:`run_adaptation`, serves both drivers: here it gets an in-process
:class:`~atla_ms.learners.learner.Learner` and collector; on Ray it gets a learner actor and
rollout workers with the same methods (:mod:`atla_ms.runtime.ray_adaptation`). So both
paths update the same way, and with one worker they collect the same episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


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
    """Alg. 2's loop over an adapting learner (``Learner(..., adapt_from=...)``) and a collector.
    The reward of an iteration is that of the episodes collected before its update."""
    rng = np.random.default_rng(seed)
    returns, successes, transitions = [], [], 0
    for _ in range(iterations):
        collected = collector.collect(tool, episodes, int(rng.integers(2**31 - 1)))
        returns.append(float(np.mean([e.episode_return for e in collected])))
        successes.append(float(np.mean([e.info["success"] for e in collected])))
        transitions += sum(len(e) for e in collected)
        learner.add_and_update(collected)
    return AdaptationResult(tool, seed, returns, successes, transitions, learner.state()["sac"] if keep_state else None)


def trained_sac_state(trainer, checkpoint: Path) -> dict:
    """The SAC state of a checkpoint of ``trainer``'s run (identity checked)."""
    from atla_ms.learners.checkpoint import load_checkpoint

    return load_checkpoint(checkpoint, expect=trainer.identity)["learner"]["sac"]


def sac_from_state(trainer, sac_state: dict):
    """A SAC of ``trainer``'s shapes holding ``sac_state`` (to act, record or save)."""
    from atla_ms.learners.sac import SAC, SACConfig

    sac = SAC(
        trainer.spec,
        trainer.action_dim,
        None if trainer.table is None else trainer.table.vectors,
        SACConfig(**sac_state["config"]),
    )
    sac.load_state_dict(sac_state)
    return sac


def adapt(
    trainer,
    sac_state: dict,
    tool: str,
    iterations: int = 10,
    episodes: int | None = None,
    seed: int = 0,
    keep_state: bool = False,
) -> AdaptationResult:
    """Alg. 2 in this process, on ``trainer``'s env. The trainer's own networks are untouched."""
    from atla_ms.learners.learner import Learner
    from atla_ms.learners.trainer import LocalCollector

    learner = Learner(*trainer.learner_args(seed), adapt_from=sac_state)
    collector = LocalCollector(trainer.env, trainer.spec, learner.sac, trainer.table)
    return run_adaptation(
        learner, collector, tool, iterations, episodes or trainer.config.episodes_per_collect, seed, keep_state
    )
