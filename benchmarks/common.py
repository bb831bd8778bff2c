"""Shared helper for benchmarks: a figure printed as a ratio to a same-run baseline.

This machine is noisy, so an absolute time means little: every benchmark measures its
baseline in the same run, interleaved with the candidate, and reports the ratio.
"""

from __future__ import annotations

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
        return (
            f"{self.name:<48} {self.value:>10.4g} {self.unit:<10} "
            f"baseline {self.baseline:>10.4g}  ratio {self.ratio:6.3f}{verdict}"
        )
