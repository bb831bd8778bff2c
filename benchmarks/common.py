"""Shared helpers for benchmarks: timing and printing figures as ratios to a same-run baseline.

This machine is noisy, so an absolute time means little: every benchmark measures its
baseline in the same run, interleaved with the candidate, and reports the ratio.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class Figure:
    name: str
    value: float
    baseline: float
    unit: str
    higher_is_better: bool = True
    target: float | None = None
    """Minimum (or maximum, when lower is better) acceptable ratio, if the issue set one."""

    @property
    def ratio(self) -> float:
        return self.value / self.baseline if self.baseline else float("nan")

    def line(self) -> str:
        verdict = ""
        if self.target is not None:
            ok = self.ratio >= self.target if self.higher_is_better else self.ratio <= self.target
            verdict = f"  target {'>=' if self.higher_is_better else '<='} {self.target:g}: {'ok' if ok else 'MISSED'}"
        return f"{self.name:<48} {self.value:>10.4g} {self.unit:<10} baseline {self.baseline:>10.4g}  ratio {self.ratio:6.3f}{verdict}"


def best_of(fn: Callable[[], None], repeats: int = 3) -> float:
    """Median wall time of ``fn`` over ``repeats`` runs (seconds)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
