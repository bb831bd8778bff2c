"""The paper's three questions as comparisons between methods, each answered from adaptation
curves: reproduced, not reproduced or inconclusive, by the probability of improvement's 95%
interval on the paper's metric, against the direction the paper's own Table A3 shows on the
same task and tools."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from atla_ms.eval.protocol import METRICS_SHORT, Curve, scores
from atla_ms.eval.statistics import Interval, probability_of_improvement


@dataclass(frozen=True)
class Comparison:
    question: str
    x: str
    y: str
    asks: str


COMPARISONS = (
    Comparison("Q1", "atla", "at", "language, with meta-learning"),
    Comparison("Q1", "at-tinyla", "at", "a small language model, with meta-learning"),
    Comparison("Q2", "atla", "sac-la", "meta-learning, with language"),
    Comparison("Q2", "at", "sac", "meta-learning, without language"),
    Comparison("Q3", "atla", "at-tinyla", "a richer language model"),
    Comparison("control", "atla", "at-xl", "language, against more parameters and no language"),
    Comparison("control", "sac-la", "sac", "language, without meta-learning"),
)

METRICS = ("best", "first", "final", "mean")


@dataclass(frozen=True)
class Answer:
    comparison: Comparison
    paper_difference: float | None
    """The paper's mean over the same tools of X minus Y (Table A3), None where it has no row."""
    difference: float
    """Our mean score of X minus Y on the paper's metric, over (tool, seed)."""
    improvement: dict[str, Interval]
    """P(X > Y) per metric."""

    @property
    def verdict(self) -> str:
        """On the paper's metric: the paper's direction (X > Y where it has no figures)
        reproduced where the interval of P(X > Y) lies wholly on its side of 0.5, not
        reproduced where it lies wholly on the other side, inconclusive otherwise."""
        p = self.improvement["best"]
        if self.paper_difference == 0:
            return "no direction in the paper"
        claims_x = self.paper_difference is None or self.paper_difference > 0
        if (p.low > 0.5) if claims_x else (p.high < 0.5):
            return "reproduced"
        if (p.high < 0.5) if claims_x else (p.low > 0.5):
            return "not reproduced"
        return "inconclusive"


def answers(curves: list[Curve], paper: dict[str, dict[str, tuple[float, float]]] | None = None) -> list[Answer]:
    """Every comparison of COMPARISONS whose two methods both have curves. ``paper``: Table
    A3 of the same task ({method: {tool: (mean, std)}}), or None (an ablation)."""
    methods = {c.method for c in curves}
    tools = sorted({c.tool for c in curves})
    out = []
    for comparison in COMPARISONS:
        if not {comparison.x, comparison.y} <= methods:
            continue
        x_best, y_best = scores(curves, comparison.x, "best"), scores(curves, comparison.y, "best")
        rows = paper or {}
        paper_difference = None
        if all(m in rows and all(t in rows[m] for t in tools) for m in (comparison.x, comparison.y)):
            paper_difference = float(np.mean([rows[comparison.x][t][0] - rows[comparison.y][t][0] for t in tools]))
        out.append(
            Answer(
                comparison,
                paper_difference,
                float(np.mean(list(x_best.values())) - np.mean(list(y_best.values()))),
                {
                    m: probability_of_improvement(scores(curves, comparison.x, m), scores(curves, comparison.y, m))
                    for m in METRICS
                },
            )
        )
    return out


def questions_table(curves: list[Curve], paper: dict | None = None) -> str:
    """A Markdown table: one row per comparison with the paper's difference, ours, P(X > Y)
    per metric and the verdict on the paper's metric; empty where no comparison applies."""
    rows = answers(curves, paper)
    if not rows:
        return ""
    header = " | ".join(f"P(X > Y): {METRICS_SHORT[m]}" for m in METRICS)
    lines = [
        f"| question | X vs Y | what it asks | paper: X - Y | ours: X - Y | {header} | answer |",
        "|---|---|---|---|---|" + "---|" * len(METRICS) + "---|",
    ]
    for a in rows:
        c = a.comparison
        paper_cell = "-" if a.paper_difference is None else f"{a.paper_difference:+.1f}"
        cells = " | ".join(str(a.improvement[m]) for m in METRICS)
        lines.append(
            f"| {c.question} | {c.x} vs {c.y} | {c.asks} | {paper_cell} | {a.difference:+.2f} | {cells} | "
            f"**{a.verdict}** |"
        )
    return "\n".join(lines) + "\n"
