"""Report tables computed from adaptation curves: a Markdown table laid out like the paper's
Table A3 (report rows x test tools), the paper's own rows beneath, and the aggregates over
(test tool, training seed) with their 95% intervals. Per-tool "±" is the population SD over
seeds (ddof 0)."""

from __future__ import annotations

import csv

import numpy as np

from atla_ms.eval.curves import Curve, labels, scores, summarize
from atla_ms.eval.statistics import iqm_interval, mean_interval, probability_of_improvement, signed_mean
from atla_ms.tools.library import assets_dir


def _per_seed_means(curves: list[Curve], method: str, metric: str) -> np.ndarray:
    """Mean over tools of ``metric``, one value per (train, eval) seed."""
    per_seed: dict[tuple[int, int], list[float]] = {}
    for c in curves:
        if c.label == method:
            per_seed.setdefault((c.train_seed, c.eval_seed), []).append(getattr(c, metric))
    return np.array([np.mean(v) for v in per_seed.values()])


def _cell(values_mean: float, values_std: float, n: int) -> str:
    return f"{values_mean:.1f} (n = 1)" if n == 1 else f"{values_mean:.1f} ± {values_std:.1f}"


def markdown_table(curves: list[Curve], metric: str = "best", paper: dict | None = None) -> str:
    """Rows: methods; columns: tools, then the mean over tools; cells: mean ± std over seeds
    (``n = 1`` where there is one). The best mean of each column is in bold. ``paper``: the
    paper's Table A3 rows of the same task ({method: {tool: (mean, std)}}), shown beneath."""
    if not curves:
        return "(no results)\n"
    stats = summarize(curves)
    methods = labels(curves)
    tools = list(dict.fromkeys(c.tool for c in curves))
    columns = {
        t: {
            m: (stats[(m, t)][f"{metric}_mean"], stats[(m, t)][f"{metric}_std"], stats[(m, t)]["n"])
            for m in methods
            if (m, t) in stats
        }
        for t in tools
    }
    columns["mean"] = {}
    for m in methods:
        values = _per_seed_means(curves, m, metric)
        columns["mean"][m] = (float(values.mean()), float(values.std()), len(values))
    best = {name: max(mean for mean, _, _ in column.values()) for name, column in columns.items()}
    lines = ["| Method | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for method in methods:
        cells = []
        for name, column in columns.items():
            if method not in column:
                cells.append("-")
                continue
            text = _cell(*column[method])
            cells.append(f"**{text}**" if len(methods) > 1 and column[method][0] == best[name] else text)
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    for method, row in (paper or {}).items():
        if all(t in row for t in tools):
            mean = np.mean([row[t][0] for t in tools])
            cells = [f"{row[t][0]:.1f} ± {row[t][1]:.1f}" for t in tools] + [f"{mean:.1f}"]
            lines.append(f"| paper: {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def paper_table(task: str) -> dict[str, dict[str, tuple[float, float]]]:
    """The paper's Table A3 for ``task`` (post-adaptation reward, mean and std over 3 seeds):
    {method: {tool: (mean, std)}}, from ``assets/paper/table_a3.csv``."""
    rows: dict[str, dict[str, tuple[float, float]]] = {}
    path = assets_dir() / "paper" / "table_a3.csv"
    if not path.is_file():  # an assets folder of one's own without the paper's table
        return rows
    with open(path, newline="") as f:
        for row in csv.DictReader(line for line in f if not line.startswith("#")):
            if row["task"] == task:
                rows.setdefault(row["method"], {})[row["tool"]] = (float(row["mean"]), float(row["std"]))
    return rows


def aggregate_table(curves: list[Curve], metrics: tuple[str, ...] = ("best", "first", "final", "mean")) -> str:
    """Per method and metric: the mean and the IQM over (test tool, training seed) with
    stratified-bootstrap 95% intervals."""
    methods = labels(curves)
    header = " | ".join(f"{m}: mean [95% CI] | {m}: IQM [95% CI]" for m in metrics)
    lines = [f"| Method | {header} |", "|---|" + "---|---|" * len(metrics)]
    for method in methods:
        cells = []
        for metric in metrics:
            s = scores(curves, method, metric)
            cells += [str(mean_interval(s)), str(iqm_interval(s))]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def adaptation_table(curves: list[Curve]) -> str:
    """Does adapting improve on the start? Per method, paired by (test tool, training seed): the
    final reward and the curve's mean minus the zero-shot reward, with stratified-bootstrap 95%
    intervals, and how many pairs end above their start."""
    lines = [
        "| Method | final - zero-shot [95% CI] | curve mean - zero-shot [95% CI] | end above zero-shot |",
        "|---|---|---|---|",
    ]
    for method in labels(curves):
        first, final, mean = (scores(curves, method, metric) for metric in ("first", "final", "mean"))
        gain = {k: final[k] - first[k] for k in first}
        higher = sum(v > 0 for v in gain.values())
        lines.append(
            f"| {method} | {signed_mean(gain)} | {signed_mean({k: mean[k] - first[k] for k in first})} "
            f"| {higher}/{len(gain)} |"
        )
    return "\n".join(lines) + "\n"


def improvement_table(
    curves: list[Curve], reference: str = "atla", metrics: tuple[str, ...] = ("best", "final", "mean")
) -> str:
    """P(``reference`` > baseline) per baseline and metric (each run against each run on every
    tool, tools weighing equally), with a 95% interval; empty without ``reference``."""
    methods = labels(curves)
    if reference not in methods or len(methods) < 2:
        return ""
    lines = ["| P(" + reference + " > baseline) | " + " | ".join(metrics) + " |", "|---|" + "---|" * len(metrics)]
    for other in methods:
        if other == reference:
            continue
        cells = []
        for metric in metrics:
            try:
                cells.append(
                    str(probability_of_improvement(scores(curves, reference, metric), scores(curves, other, metric)))
                )
            except ValueError:
                cells.append("-")
        lines.append(f"| {other} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
