"""How the answers change with the training budget: each method's score (zero-shot, final and
the paper's best) against the transitions it trained on, with stratified-bootstrap 95%
intervals, and the paper's comparisons' P(X > Y) at each budget. Each budget's results are
an experiment of their own (a ``results.csv``); the transitions are what the budget's
definition trains, so a point sits where its budget says, not where a run happened to stop."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from atla_ms.errors import UserError
from atla_ms.eval.budgets import get_budget
from atla_ms.eval.curves import Curve, scores
from atla_ms.eval.plots import save_png
from atla_ms.eval.questions import COMPARISONS, Comparison
from atla_ms.eval.statistics import Interval, mean_interval, probability_of_improvement
from atla_ms.learners.adaptation import METRICS_SHORT
from atla_ms.learners.methods import METHODS

SCORE_METRICS = ("first", "final", "best")
"""Zero-shot, after the last round, and the paper's metric."""
BUDGET_COMPARISONS = tuple(c for c in COMPARISONS if (c.x, c.y) in {("atla", "at"), ("atla", "sac-la"), ("at", "sac")})
"""P(ATLA > AT), P(ATLA > SAC-LA) and P(AT > SAC): the questions every budget's runs answer."""


@dataclass(frozen=True)
class BudgetResults:
    """One budget's adaptation curves (the plain methods only: an ablation is not a point)."""

    budget: str
    transitions: int
    curves: list[Curve]
    checkpoints: dict[tuple[str, int], int] = field(default_factory=dict)
    """(method, seed) -> training transitions at its ``best.pt``, where the results' ledger
    keeps the training curve (:meth:`~atla_ms.eval.ledger.Ledger.best_checkpoints`)."""

    @cached_property
    def methods(self) -> list[str]:
        present = {c.method for c in self.curves}
        return [m for m in METHODS if m in present] + sorted(present - set(METHODS))

    @cached_property
    def intervals(self) -> dict[tuple[str, str], Interval]:
        """(method, metric) -> its mean with a 95% interval, and (method, "gain") -> final minus
        zero-shot, paired by (tool, seed): bootstrapped once for the table and the figure."""
        out = {}
        for method in self.methods:
            per_metric = {m: scores(self.curves, method, m) for m in SCORE_METRICS}
            out.update({(method, m): mean_interval(s) for m, s in per_metric.items()})
            first, final = per_metric["first"], per_metric["final"]
            out[method, "gain"] = mean_interval({k: final[k] - first[k] for k in first})
        return out

    @cached_property
    def improvements(self) -> dict[Comparison, Interval]:
        """P(X > Y) on the paper's metric for each of :data:`BUDGET_COMPARISONS` both sides ran."""
        return {
            c: probability_of_improvement(scores(self.curves, c.x, "best"), scores(self.curves, c.y, "best"))
            for c in BUDGET_COMPARISONS
            if {c.x, c.y} <= set(self.methods)
        }


def budget_results(
    task: str, budget: str, curves: list[Curve], checkpoints: dict[tuple[str, int], int] | None = None
) -> BudgetResults:
    plain = [c for c in curves if not c.ablations]
    if not plain:
        raise UserError(f"the {budget} results hold no curve of a plain method (only ablations): give another file")
    return BudgetResults(budget, get_budget(budget).transitions(task), plain, checkpoints or {})


def _seeds_and_tools(curves: list[Curve], method: str) -> str:
    mine = [c for c in curves if c.method == method]
    return f"{len({c.train_seed for c in mine})} x {len({c.tool for c in mine})}"


def _side_by_side(x: int, k: int, n: int) -> float:
    """The k-th of n series' position at x on a log axis, spread a little around x."""
    return x * (1 + 0.04 * (k - (n - 1) / 2))


@dataclass(frozen=True)
class PaperReference:
    """Where the paper's own runs sit: each method's Table A3 mean over the tools, at its budget."""

    transitions: int
    means: dict[str, float]


def paper_reference(task: str, tools: set[str]) -> PaperReference:
    """Table A3's means over ``tools`` for the methods it has all of them for."""
    from atla_ms.eval.tables import paper_table

    rows = paper_table(task).items()
    means = {m: float(np.mean([row[t][0] for t in tools])) for m, row in rows if tools <= set(row)}
    return PaperReference(get_budget("paper").transitions(task), means)


def budget_tables(points: list[BudgetResults], paper: PaperReference | None = None) -> str:
    """Markdown: each method's scores per budget (and the paper's Table A3 mean, ``paper``),
    then each comparison's P(X > Y) on the paper's metric per budget."""
    points = sorted(points, key=lambda p: p.transitions)
    paper_means = paper.means if paper else {}
    methods = list(dict.fromkeys(m for p in points for m in p.methods))
    head = " | ".join(METRICS_SHORT[m] for m in SCORE_METRICS)
    lines = [
        f"| method | budget | training transitions | seeds x tools | {head} | final - zero-shot |",
        "|---|---|---|---|" + "---|" * len(SCORE_METRICS) + "---|",
    ]
    for method in methods:
        for p in points:
            if method not in p.methods:
                continue
            cells = " | ".join(str(p.intervals[method, m]) for m in SCORE_METRICS)
            lines.append(
                f"| {method} | {p.budget} | {p.transitions:,} | {_seeds_and_tools(p.curves, method)} | {cells} | "
                f"{p.intervals[method, 'gain'].text(signed=True)} |"
            )
        if method in paper_means:
            dashes = " | ".join("-" for _ in SCORE_METRICS[:-1])
            lines.append(
                f"| {method} | the paper's Table A3 | {paper.transitions:,} | 3 seeds | {dashes} | "
                f"{paper_means[method]:.2f} | - |"
            )
    lines += ["", "| X vs Y | what it asks | " + " | ".join(p.budget for p in points) + " |"]
    lines.append("|---|---|" + "---|" * len(points))
    for c in BUDGET_COMPARISONS:
        cells = [str(p.improvements[c]) if c in p.improvements else "-" for p in points]
        if any(cell != "-" for cell in cells):
            lines.append(f"| P({c.x} > {c.y}) | {c.asks} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n" + checkpoint_table(points)


def checkpoint_table(points: list[BudgetResults]) -> str:
    """Markdown: where in its training each point's checkpoint was taken, per seed, for the
    budgets whose ledger keeps the training curves ('' where none does)."""
    rows = []
    for p in sorted(points, key=lambda p: p.transitions):
        for method in p.methods:
            seeds = sorted(s for m, s in p.checkpoints if m == method)
            if seeds:
                at = [p.checkpoints[method, s] for s in seeds]
                rows.append(
                    f"| {method} | {p.budget} | {', '.join(map(str, seeds))} | {' / '.join(f'{t:,}' for t in at)} | "
                    f"{' / '.join(f'{t / p.transitions:.2f}' for t in at)} |"
                )
    if not rows:
        return ""
    head = [
        "",
        "Which checkpoint each point adapts: `best.pt`, the highest running training return, which a",
        "longer budget can reach early. Its training transitions per seed, and their share of the budget",
        "(a budget whose results have no ledger beside them, `experiment.json`, keeps no training curve):",
        "",
        "| method | budget | seeds | transitions at best.pt | share of the budget |",
        "|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


def plot_budgets(path: Path, points: list[BudgetResults], title: str = "", paper: PaperReference | None = None) -> Path:
    """One panel per score (mean and 95% interval against training transitions, log axis;
    ``paper``'s Table A3 means as open markers on the paper's metric), and one of P(X > Y) on
    the paper's metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = sorted(points, key=lambda p: p.transitions)
    methods = list(dict.fromkeys(m for p in points for m in p.methods))
    fig, axes = plt.subplots(1, len(SCORE_METRICS) + 1, figsize=(3.4 * (len(SCORE_METRICS) + 1), 3.2), dpi=100)
    for ax, metric in zip(axes, SCORE_METRICS):
        for k, method in enumerate(methods):
            have = [p for p in points if method in p.methods]
            intervals = [p.intervals[method, metric] for p in have]
            x = [_side_by_side(p.transitions, k, len(methods)) for p in have]
            y = [i.estimate for i in intervals]
            err = [[i.estimate - i.low for i in intervals], [i.high - i.estimate for i in intervals]]
            ax.errorbar(x, y, yerr=err, fmt="o-", color=f"C{k}", capsize=3, label=method)
            if metric == "best" and paper and method in paper.means:
                ax.plot([paper.transitions], [paper.means[method]], "o", mfc="none", color=f"C{k}")
        ax.set_title(METRICS_SHORT[metric], fontsize=9)
        ax.set_ylabel("return (paper units)")
    ax = axes[-1]
    for k, c in enumerate(BUDGET_COMPARISONS):
        have = [p for p in points if c in p.improvements]
        if not have:
            continue
        intervals = [p.improvements[c] for p in have]
        x = [_side_by_side(p.transitions, k, len(BUDGET_COMPARISONS)) for p in have]
        err = [[i.estimate - i.low for i in intervals], [i.high - i.estimate for i in intervals]]
        ax.errorbar(x, [i.estimate for i in intervals], yerr=err, fmt="s-", color=f"C{k + 5}", capsize=3,
                    label=f"P({c.x} > {c.y})")  # fmt: skip
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    ax.set_ylim(0, 1)
    ax.set_title(f"P(X > Y): {METRICS_SHORT['best']}", fontsize=9)
    ax.legend(fontsize=7)
    ticks = {p.transitions: f"{p.budget}\n{p.transitions:,}" for p in points}
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("training transitions")
        best_panel = ax is axes[len(SCORE_METRICS) - 1]
        shown = (
            {**ticks, paper.transitions: "paper (open:\nTable A3)"} if paper and paper.means and best_panel else ticks
        )
        ax.set_xticks(list(shown), list(shown.values()), fontsize=7)
        ax.minorticks_off()
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return save_png(fig, path)
