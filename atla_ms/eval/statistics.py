"""Aggregates with uncertainty over (test tool, training seed) scores, following Agarwal et
al. (NeurIPS 2021, "Deep RL at the edge of the statistical precipice"): the mean and the
interquartile mean (IQM), each with a stratified-bootstrap 95% confidence interval, and the
probability that one method improves on another (per tool, every run of one against every
run of the other; tools weigh equally).

Scores are given as ``{(tool, seed): value}``. A bootstrap replicate resamples the seeds
within each tool with replacement (the strata are tools), so every replicate still covers
every test tool, and a method's interval reflects the training seeds' spread on each tool.
Written with numpy alone: the interval and the pairing are a few lines, and scipy's
``bootstrap`` has no stratified resampling.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Scores = dict[tuple[str, int], float]

BOOTSTRAP_REPLICATES = 2000
CONFIDENCE = 0.95


def iqm(values: np.ndarray) -> float:
    """Mean of the middle 50% of the values (the 25% trimmed mean)."""
    values = np.sort(np.asarray(values, float).ravel())
    n = len(values)
    lo, hi = int(np.floor(0.25 * n)), int(np.ceil(0.75 * n))
    return float(values[lo:hi].mean()) if hi > lo else float(values.mean())


@dataclass(frozen=True)
class Interval:
    estimate: float
    low: float
    high: float
    n: int
    """Scores the estimate is over (tools x seeds)."""
    resampled: bool = True
    """False where no tool has two seeds to resample: then there is no interval."""

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2

    def __str__(self) -> str:
        return self.text()

    def text(self, signed: bool = False) -> str:
        """``9.90 [9.57, 10.23]`` (``+0.30 [-0.25, +0.84]`` signed), or ``9.90 (n = 9)`` where
        there is no interval to give."""
        f = "+.2f" if signed else ".2f"
        if self.n < 2 or not self.resampled:
            return f"{self.estimate:{f}} (n = {self.n})"
        return f"{self.estimate:{f}} [{self.low:{f}}, {self.high:{f}}]"


def _strata(scores: Scores) -> list[np.ndarray]:
    tools = sorted({tool for tool, _ in scores})
    return [np.array([v for (t, _), v in sorted(scores.items()) if t == tool]) for tool in tools]


def stratified_bootstrap(
    scores: Scores, statistic: Callable[[np.ndarray], float], seed: int = 0, replicates: int = BOOTSTRAP_REPLICATES
) -> Interval:
    """``statistic`` of all scores with its percentile interval over replicates that resample
    the seeds within each tool."""
    strata = _strata(scores)
    estimate = statistic(np.concatenate(strata))
    n = sum(len(s) for s in strata)
    if all(len(s) < 2 for s in strata):
        return Interval(estimate, estimate, estimate, n, resampled=False)
    rng = np.random.default_rng(seed)
    values = np.empty(replicates)
    for r in range(replicates):
        values[r] = statistic(np.concatenate([s[rng.integers(len(s), size=len(s))] for s in strata]))
    alpha = (1 - CONFIDENCE) / 2
    return Interval(estimate, float(np.quantile(values, alpha)), float(np.quantile(values, 1 - alpha)), n)


def normal_interval(values) -> Interval:
    """The mean of independent values (episodes from distinct starts, or paired differences)
    with its 95% normal interval, mean +- 1.96 standard errors: for samples with no strata to
    bootstrap, such as one tool's evaluation episodes."""
    values = np.asarray(values, float).ravel()
    mean = float(values.mean())
    half = 1.96 * values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else 0.0
    return Interval(mean, mean - half, mean + half, len(values))


def mean_interval(scores: Scores, seed: int = 0) -> Interval:
    return stratified_bootstrap(scores, lambda v: float(np.mean(v)), seed)


def signed_mean(differences: Scores, seed: int = 0) -> str:
    """A paired difference's mean with its 95% interval, signs shown: ``+0.30 [-0.25, +0.84]``;
    ``-2.65 (n = 9)`` where no tool has two seeds to resample (no interval to give)."""
    return mean_interval(differences, seed).text(signed=True)


def iqm_interval(scores: Scores, seed: int = 0) -> Interval:
    return stratified_bootstrap(scores, iqm, seed)


def _improvement(x: list[np.ndarray], y: list[np.ndarray]) -> float:
    """Mean over tools of P(a run of X beats a run of Y on that tool), ties counting one half."""
    per_tool = []
    for xs, ys in zip(x, y):
        diff = xs[:, None] - ys[None, :]
        per_tool.append(float(np.mean((diff > 0) + 0.5 * (diff == 0))))
    return float(np.mean(per_tool))


def probability_of_improvement(x: Scores, y: Scores, seed: int = 0, replicates: int = BOOTSTRAP_REPLICATES) -> Interval:
    """P(X > Y) as Agarwal et al. define it: on each tool both methods ran, the share of
    (run of X, run of Y) pairs where X's score is higher (the Mann-Whitney count, ties one
    half), averaged over tools. Training seeds of two methods are independent runs, so every
    run of one is compared with every run of the other. The interval resamples each method's
    seeds within each tool, separately."""
    tools = sorted({t for t, _ in x} & {t for t, _ in y})
    if not tools:
        raise ValueError("the two methods share no test tool")
    xs = [np.array([v for (t, _), v in sorted(x.items()) if t == tool]) for tool in tools]
    ys = [np.array([v for (t, _), v in sorted(y.items()) if t == tool]) for tool in tools]
    estimate = _improvement(xs, ys)
    n = sum(len(a) * len(b) for a, b in zip(xs, ys))
    if all(len(a) < 2 and len(b) < 2 for a, b in zip(xs, ys)):
        return Interval(estimate, estimate, estimate, n, resampled=False)
    rng = np.random.default_rng(seed)
    values = np.empty(replicates)
    for r in range(replicates):
        values[r] = _improvement(
            [a[rng.integers(len(a), size=len(a))] for a in xs], [b[rng.integers(len(b), size=len(b))] for b in ys]
        )
    alpha = (1 - CONFIDENCE) / 2
    return Interval(estimate, float(np.quantile(values, alpha)), float(np.quantile(values, 1 - alpha)), n)
