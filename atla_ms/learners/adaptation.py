"""Test-time adaptation (paper Alg. 2): from a trained SAC, B_nu rounds of collect + update on
one unseen tool, with its descriptions, a fresh base buffer and no meta samples.

One loop, :func:`run_adaptation`, serves both drivers: in this process
(:mod:`atla_ms.learners.local_adaptation`) it gets a :class:`~atla_ms.learners.learner.Learner`
in ADAPTING mode and a collector; on Ray (:mod:`atla_ms.runtime.ray_adaptation`) a learner
actor and rollout workers with the same methods. So both paths update the same way, and with
one worker they collect the same episodes.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from atla_ms.errors import ConfigError
from atla_ms.learners.rollout import draw_seed

#: The paper's adaptation budget: B_nu = 10 rounds of 20 exploration episodes (about 500 push
#: transitions) each; the default of ``atla-ms evaluate``, ``adapt``, ``video --adapted`` and
#: the quickstart, and of experiments from the ``medium`` budget up. In 2-episode rounds every
#: variant lost reward; in these the runs measured end at their start or above it on average
#: (docs/results/findings.md, sections 5, 7 and 15).
PAPER_ROUNDS = 10
PAPER_ROUND_EPISODES = 20


def check_rounds(iterations: int | None, episodes: int | None) -> None:
    """Refuse adaptation rounds that cannot run (None: not given here, or the run's own)."""
    if iterations is not None and iterations < 1:
        raise ConfigError(f"--iterations must be 1 or more adaptation rounds, not {iterations}")
    if episodes is not None and episodes < 1:
        raise ConfigError(f"--episodes must be 1 or more per adaptation round, not {episodes}")


def round_episodes(episodes: int | None, run_episodes: int) -> int:
    """Exploration episodes per adaptation round: ``episodes``, or for None the trained run's
    own episodes per collection (``run_episodes``), as records written before rounds had a
    default meant."""
    return episodes or run_episodes


class RewardCurve:
    """Mixin for anything with an adaptation curve: the metrics reports use.

    ``returns`` are the exploration episodes' mean returns, one per adaptation iteration
    (stochastic, collected before that iteration's update; the first cut's only curve).
    ``eval_returns`` are the deterministic evaluation points, after ``eval_updates`` updates.
    The metrics are computed on the evaluation curve when there is one."""

    returns: list[float]
    eval_updates: list[int]
    eval_returns: list[float]

    @property
    def curve(self) -> list[float]:
        return self.eval_returns or self.returns

    @property
    def best(self) -> float:
        """The paper's metric: the highest reward reached during adaptation."""
        return max(self.curve)

    @property
    def final(self) -> float:
        return self.curve[-1]

    @property
    def first(self) -> float:
        """Zero-shot, before any adaptation update: the trained policy given the new tool's descriptions."""
        return self.curve[0]

    @property
    def mean(self) -> float:
        """The area under the curve divided by its length (the trapezoid rule over updates)."""
        if not self.eval_returns:
            return float(np.mean(self.returns))
        if len(self.eval_returns) == 1:
            return self.eval_returns[0]
        x, y = np.asarray(self.eval_updates, float), np.asarray(self.eval_returns, float)
        return float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(x)) / (x[-1] - x[0]))

    @property
    def explore_best(self) -> float:
        """The first cut's figure: the highest mean return of an iteration's exploration episodes."""
        return max(self.returns)


#: The metrics of a curve, by name, as reports show them.
METRICS = {
    "best": "highest reward reached during adaptation (the paper's metric)",
    "first": "zero-shot reward, before any update",
    "final": "reward after the last update",
    "mean": "mean over the adaptation curve (area under it)",
    "explore_best": "highest mean return of an iteration's exploration episodes (the first cut's protocol, 2 a round)",
}
METRICS_SHORT = {"best": "best (paper's metric)", "first": "zero-shot", "final": "final", "mean": "mean over the curve"}
"""Column and panel titles of reports."""


@dataclass(frozen=True)
class EvaluationPlan:
    """Deterministic evaluation of an adapting policy: ``episodes`` episodes with the mean
    action before the first update, after every ``every`` updates and after the last.

    The start states and description draws of a tool depend only on the tool and
    ``eval_set``: every method, seed and iteration meets the same K starts (common random
    numbers), so differences between them are paired; another ``eval_set`` is another sample
    of starts, which measures the protocol's own noise."""

    episodes: int = 40
    every: int = 5
    """K = 40 at 3 points (0, 5, 10 of 10) costs twice the 60 episodes of K = 10 at 6 points
    and brings one point's SD from 1.52 to 0.89 on push (docs/results/history.md), under the 1.0 target."""
    eval_set: int = 0

    def points(self, iterations: int) -> list[int]:
        """After how many updates the policy is evaluated."""
        return sorted({0, iterations, *range(0, iterations + 1, self.every)})

    def starts(self, tool: str) -> list[tuple[int, int]]:
        """(reset seed, description draw) of each evaluation episode of ``tool``."""
        rng = np.random.default_rng([self.eval_set, zlib.crc32(tool.encode())])
        return [(int(a), int(b)) for a, b in rng.integers(2**31 - 1, size=(self.episodes, 2))]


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
    eval_updates: list[int] = field(default_factory=list)
    eval_returns: list[float] = field(default_factory=list)
    eval_successes: list[float] = field(default_factory=list)
    eval_episode_returns: list[list[float]] = field(default_factory=list, repr=False)
    """Each evaluation point's K returns, in the plan's order of starts (paired across points)."""
    kept_round: int | None = None
    """With ``keep_best_round``: how many rounds were collected before the round whose weights it
    ended with (0: the trained weights); None: the last round's."""


def run_adaptation(
    learner,
    collector,
    tool: str,
    *,
    iterations: int,
    episodes: int,
    seed: int,
    keep_state: bool = False,
    plan: EvaluationPlan | None = None,
    on_round: Callable[[float], None] | None = None,
) -> AdaptationResult:
    """Alg. 2's loop over an adapting learner and a collector. The reward of an iteration is
    that of the exploration episodes collected before its update; with a ``plan``, the
    deterministic evaluation episodes are run at its points (they never enter the buffer and
    draw nothing from the exploration's random streams; the physics, though, keeps a trace of
    earlier episodes, see docs/results/history.md, so exploration after them is not bit-identical).
    ``on_round`` gets each round's exploration return once its update is done (progress)."""
    rng = np.random.default_rng(seed)
    result = AdaptationResult(tool, seed, [], [], 0)
    points = set(plan.points(iterations)) if plan is not None and plan.episodes > 0 else set()
    starts = plan.starts(tool) if points else []

    def evaluate(updates: int) -> None:
        outcomes = collector.evaluate(tool, starts)
        returns = [float(r) for r, _ in outcomes]
        result.eval_updates.append(updates)
        result.eval_returns.append(float(np.mean(returns)))
        result.eval_episode_returns.append(returns)
        result.eval_successes.append(float(np.mean([s for _, s in outcomes])))

    for i in range(iterations):
        if i in points:
            evaluate(i)
        collected = collector.collect(tool, episodes, draw_seed(rng))
        result.returns.append(float(np.mean([e.episode_return for e in collected])))
        result.successes.append(float(np.mean([e.info["success"] for e in collected])))
        result.transitions += sum(len(e) for e in collected)
        learner.add_and_update(collected)
        if on_round is not None:
            on_round(result.returns[-1])
    result.kept_round = learner.end_adaptation()
    if iterations in points:
        evaluate(iterations)
    if keep_state:
        result.sac_state = learner.state()["sac"]
    return result
