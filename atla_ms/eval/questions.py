"""The paper's three questions as comparisons between methods, each answered from adaptation
curves: reproduced, not reproduced or inconclusive, by the probability of improvement's 95%
interval on the paper's metric, against the direction the paper's own Table A3 shows on the
same task and tools. An ablation is compared with the method it ablates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from atla_ms.eval.curves import Curve, scores
from atla_ms.eval.statistics import Interval, probability_of_improvement
from atla_ms.learners.ablations import label
from atla_ms.learners.adaptation import METRICS_SHORT


@dataclass(frozen=True)
class Comparison:
    """X against Y. The verdict is on the paper's metric (``best``); the other metrics' P(X > Y)
    are shown beside it."""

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

QUESTION_METRICS = ("best", "first", "final", "mean")


@dataclass(frozen=True)
class Answer:
    comparison: Comparison
    paper_difference: float | None
    """The paper's mean over the shared tools of X minus Y (Table A3), None where it has no row."""
    paper_clear: bool
    """The paper's difference exceeds twice its standard error (from Table A3's stds over 3
    seeds); below that the paper shows no direction to reproduce."""
    difference: float
    """Our mean score of X minus Y on the paper's metric, over the shared tools."""
    improvement: dict[str, Interval]
    """P(X > Y) per metric, on the shared tools."""
    seeds: int
    """The fewest training seeds either method has on a shared tool."""

    @property
    def verdict(self) -> str:
        """On the paper's metric: the paper's direction (X > Y where it has no figures, as for
        an ablation against its base) reproduced where the interval of P(X > Y) lies wholly
        on its side of 0.5, not reproduced where it lies wholly on the other side,
        inconclusive otherwise, and always with one seed (no interval to speak of). Where the
        paper's own spread leaves its direction open, says which way ours points."""
        if self.seeds < 2:
            return "inconclusive (one seed)"
        p = self.improvement["best"]
        if self.paper_difference is not None and not self.paper_clear:
            c = self.comparison
            ours = f"{c.x} ahead" if p.low > 0.5 else f"{c.y} ahead" if p.high < 0.5 else "level"
            return f"no clear direction in the paper ({ours} here)"
        claims_x = self.paper_difference is None or self.paper_difference > 0
        if (p.low > 0.5) if claims_x else (p.high < 0.5):
            return "reproduced"
        if (p.high < 0.5) if claims_x else (p.low > 0.5):
            return "not reproduced"
        return "inconclusive"


def comparisons_for(rows: set[tuple[str, tuple[str, ...]]]) -> list[tuple[Comparison, bool]]:
    """The comparisons the report rows ``rows`` ((method, ablations) pairs) allow, each with
    whether the paper's figures apply: the paper's questions among the plain methods and among
    the runs of one set of ablations, and every ablated method against itself without its last
    ablation (the claim: the ablation hurts)."""
    out = []
    for ablations in sorted({a for _, a in rows}):
        for c in COMPARISONS:
            if {(c.x, ablations), (c.y, ablations)} <= rows:
                x, y = label(c.x, ablations), label(c.y, ablations)
                out.append((Comparison(c.question, x, y, c.asks), not ablations))
    for method, ablations in sorted(rows):  # "atla (a, b)" against "atla (a)": b's own effect
        if ablations and (method, ablations[:-1]) in rows:
            claim = f"the ablation {ablations[-1]} hurts"
            out.append((Comparison("ablation", label(method, ablations[:-1]), label(method, ablations), claim), False))
    return out


def _paper_difference(paper: dict, x: str, y: str, tools: list[str]) -> tuple[float | None, bool]:
    rows = paper or {}
    if not all(m in rows and all(t in rows[m] for t in tools) for m in (x, y)):
        return None, False
    difference = float(np.mean([rows[x][t][0] - rows[y][t][0] for t in tools]))
    # Standard error of a mean over tools of differences of means over 3 seeds each.
    se = float(np.sqrt(sum(rows[x][t][1] ** 2 + rows[y][t][1] ** 2 for t in tools) / 3) / len(tools))
    return difference, abs(difference) > 2 * se


def answers(curves: list[Curve], paper: dict[str, dict[str, tuple[float, float]]] | None = None) -> list[Answer]:
    """Every comparison the curves' methods allow (:func:`comparisons_for`). ``paper``: Table
    A3 of the same task ({method: {tool: (mean, std)}}), or None."""
    out = []
    for comparison, paper_applies in comparisons_for({(c.method, c.ablations) for c in curves}):
        per_metric = {m: (scores(curves, comparison.x, m), scores(curves, comparison.y, m)) for m in QUESTION_METRICS}
        x_best, y_best = per_metric["best"]
        tools = sorted({t for t, _ in x_best} & {t for t, _ in y_best})
        if not tools:
            continue
        seeds = min(sum(1 for t, _ in s if t == tool) for s in (x_best, y_best) for tool in tools)
        shared = {
            m: tuple({k: v for k, v in s.items() if k[0] in tools} for s in pair) for m, pair in per_metric.items()
        }
        paper_difference, paper_clear = _paper_difference(
            paper if paper_applies else None, comparison.x, comparison.y, tools
        )
        out.append(
            Answer(
                comparison,
                paper_difference,
                paper_clear,
                float(np.mean(list(shared["best"][0].values())) - np.mean(list(shared["best"][1].values()))),
                {m: probability_of_improvement(*shared[m]) for m in QUESTION_METRICS},
                seeds,
            )
        )
    return out


def questions_table(curves: list[Curve], paper: dict | None = None) -> str:
    """A Markdown table: one row per comparison with the paper's difference, ours, P(X > Y)
    per metric and the verdict on the paper's metric; empty where no comparison applies."""
    rows = answers(curves, paper)
    if not rows:
        return ""
    header = " | ".join(f"P(X > Y): {METRICS_SHORT[m]}" for m in QUESTION_METRICS)
    lines = [
        f"| question | X vs Y | what it asks | paper: X - Y | ours: X - Y | {header} | answer |",
        "|---|---|---|---|---|" + "---|" * len(QUESTION_METRICS) + "---|",
    ]
    for a in rows:
        c = a.comparison
        paper_cell = "-" if a.paper_difference is None else f"{a.paper_difference:+.2f}"
        cells = " | ".join(str(a.improvement[m]) for m in QUESTION_METRICS)
        lines.append(
            f"| {c.question} | {c.x} vs {c.y} | {c.asks} | {paper_cell} | {a.difference:+.2f} | {cells} | "
            f"**{a.verdict}** |"
        )
    return "\n".join(lines) + "\n"
