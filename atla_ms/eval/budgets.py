"""How the answers change with the training budget: each method's score (zero-shot, final and
the paper's best) against the transitions it trained on, with stratified-bootstrap 95%
intervals, and the paper's comparisons' P(X > Y) at each budget. Each budget's results are
an experiment of their own (a ``results.csv``); the transitions are what the budget's
definition trains, so a point sits where its budget says, not where a run happened to stop."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.errors import UserError
from atla_ms.eval.curves import Curve, scores
from atla_ms.eval.plots import save_png
from atla_ms.eval.questions import COMPARISONS
from atla_ms.eval.statistics import mean_interval, probability_of_improvement
from atla_ms.learners.adaptation import METRICS_SHORT
from atla_ms.learners.methods import METHODS
from atla_ms.tasks import TASKS

SCORE_METRICS = ("first", "final", "best")
"""Zero-shot, after the last round, and the paper's metric."""
BUDGET_COMPARISONS = tuple(c for c in COMPARISONS if (c.x, c.y) in {("atla", "at"), ("atla", "sac-la"), ("at", "sac")})
"""P(ATLA > AT), P(ATLA > SAC-LA) and P(AT > SAC): the questions every budget's runs answer."""


def training_transitions(task: str, budget: str) -> int:
    """Environment transitions a run of ``budget`` trains on: meta iterations x base iterations
    x episodes per collection x the task's horizon (the baselines collect as many)."""
    from atla_ms.eval.experiment import BUDGETS

    if budget not in BUDGETS:
        raise UserError(f"unknown budget {budget!r}: choose one of {', '.join(BUDGETS)}")
    b = BUDGETS[budget]
    return b["iterations"] * b["base_iterations"] * b["episodes_per_collect"] * TASKS[task][1].horizon


@dataclass(frozen=True)
class BudgetResults:
    """One budget's adaptation curves (the plain methods only: an ablation is not a point)."""

    budget: str
    transitions: int
    curves: list[Curve]

    @property
    def methods(self) -> list[str]:
        present = {c.method for c in self.curves}
        return [m for m in METHODS if m in present] + sorted(present - set(METHODS))


def budget_results(task: str, budget: str, curves: list[Curve]) -> BudgetResults:
    plain = [c for c in curves if not c.ablations]
    if not plain:
        raise UserError(f"the {budget} results hold no curve of a plain method (only ablations): give another file")
    return BudgetResults(budget, training_transitions(task, budget), plain)


def _seeds(curves: list[Curve], method: str) -> int:
    return len({c.train_seed for c in curves if c.method == method})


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
    return PaperReference(training_transitions(task, "paper"), means)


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
            per_metric = {m: scores(p.curves, method, m) for m in SCORE_METRICS}
            gain = {k: per_metric["final"][k] - per_metric["first"][k] for k in per_metric["first"]}
            cells = " | ".join(str(mean_interval(per_metric[m])) for m in SCORE_METRICS)
            lines.append(
                f"| {method} | {p.budget} | {p.transitions:,} | {_seeds(p.curves, method)} x "
                f"{len({t for t, _ in per_metric['first']})} | {cells} | {mean_interval(gain).text(signed=True)} |"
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
        cells = []
        for p in points:
            if {c.x, c.y} <= set(p.methods):
                cells.append(
                    str(probability_of_improvement(scores(p.curves, c.x, "best"), scores(p.curves, c.y, "best")))
                )
            else:
                cells.append("-")
        if any(cell != "-" for cell in cells):
            lines.append(f"| P({c.x} > {c.y}) | {c.asks} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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
            intervals = [mean_interval(scores(p.curves, method, metric)) for p in have]
            x = [p.transitions * (1 + 0.04 * (k - len(methods) / 2)) for p in have]  # side by side
            y = [i.estimate for i in intervals]
            err = [[i.estimate - i.low for i in intervals], [i.high - i.estimate for i in intervals]]
            ax.errorbar(x, y, yerr=err, fmt="o-", color=f"C{k}", capsize=3, label=method)
            if metric == "best" and paper and method in paper.means:
                ax.plot([paper.transitions], [paper.means[method]], "o", mfc="none", color=f"C{k}")
        ax.set_title(METRICS_SHORT[metric], fontsize=9)
        ax.set_ylabel("return (paper units)")
    ax = axes[-1]
    for k, c in enumerate(BUDGET_COMPARISONS):
        have = [p for p in points if {c.x, c.y} <= set(p.methods)]
        if not have:
            continue
        intervals = [
            probability_of_improvement(scores(p.curves, c.x, "best"), scores(p.curves, c.y, "best")) for p in have
        ]
        x = [p.transitions * (1 + 0.04 * (k - 1)) for p in have]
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
