"""Reports computed from adaptation curves: results.csv, a Markdown table laid out like the
paper's Table A3 (methods x test tools), and adaptation-curve plots."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from atla_ms.atomic import atomic_file, write_text_atomic
from atla_ms.errors import EvaluationError
from atla_ms.eval.protocol import Curve, scores, summarize
from atla_ms.eval.questions import questions_table
from atla_ms.eval.statistics import iqm_interval, mean_interval, probability_of_improvement
from atla_ms.learners.adaptation import METRICS_SHORT
from atla_ms.tools.library import assets_dir

COLUMNS = ["method", "train_seed", "eval_seed", "tool", "iteration", "return", "success", "eval_return", "eval_success"]


def write_results_csv(path: Path, curves: list[Curve]) -> Path:
    """One row per adaptation iteration and curve. ``return``/``success``: the iteration's
    exploration episodes; ``eval_return``/``eval_success``: the deterministic evaluation with
    the same weights (after ``iteration - 1`` updates), where one was made. A last row,
    iteration B_nu + 1, holds the evaluation after the last update."""
    with atomic_file(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for c in curves:
            evaluated = dict(zip(c.eval_updates, zip(c.eval_returns, c.eval_successes or [None] * len(c.eval_returns))))
            for i in range(max(len(c.returns), max(c.eval_updates, default=-1) + 1)):
                explore = (
                    (f"{c.returns[i]:.4f}", f"{c.successes[i]:.3f}" if c.successes else "")
                    if i < len(c.returns)
                    else ("", "")
                )
                value, success = evaluated.get(i, (None, None))
                evaluation = (
                    ("", "") if value is None else (f"{value:.4f}", "" if success is None else f"{success:.3f}")
                )
                writer.writerow([c.method, c.train_seed, c.eval_seed, c.tool, i + 1, *explore, *evaluation])
    return Path(path)


def read_results_csv(path: Path) -> list[Curve]:
    """The curves a ``results.csv`` holds (also one written before evaluation episodes existed)."""
    curves: dict[tuple, Curve] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["method"], int(row["train_seed"]), int(row["eval_seed"]), row["tool"])
            curve = curves.setdefault(key, Curve(*key, returns=[], successes=[]))
            if row["return"]:
                curve.returns.append(float(row["return"]))
                if row["success"]:
                    curve.successes.append(float(row["success"]))
            if row.get("eval_return"):
                curve.eval_updates.append(int(row["iteration"]) - 1)
                curve.eval_returns.append(float(row["eval_return"]))
                if row.get("eval_success"):
                    curve.eval_successes.append(float(row["eval_success"]))
    return list(curves.values())


def _per_seed_means(curves: list[Curve], method: str, metric: str) -> np.ndarray:
    """Mean over tools of ``metric``, one value per (train, eval) seed."""
    per_seed: dict[tuple[int, int], list[float]] = {}
    for c in curves:
        if c.method == method:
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
    methods = list(dict.fromkeys(c.method for c in curves))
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
    methods = list(dict.fromkeys(c.method for c in curves))
    header = " | ".join(f"{m}: mean [95% CI] | {m}: IQM [95% CI]" for m in metrics)
    lines = [f"| Method | {header} |", "|---|" + "---|---|" * len(metrics)]
    for method in methods:
        cells = []
        for metric in metrics:
            s = scores(curves, method, metric)
            cells += [str(mean_interval(s)), str(iqm_interval(s))]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def improvement_table(
    curves: list[Curve], reference: str = "atla", metrics: tuple[str, ...] = ("best", "final", "mean")
) -> str:
    """P(``reference`` > baseline) per baseline and metric (each run against each run on every
    tool, tools weighing equally), with a 95% interval; empty without ``reference``."""
    methods = list(dict.fromkeys(c.method for c in curves))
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


def plot_intervals(
    path: Path, curves: list[Curve], metrics: tuple[str, ...] = ("best", "first", "final", "mean")
) -> Path:
    """Mean and IQM per method and metric with their 95% intervals, one panel per metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(c.method for c in curves))
    fig, axes = plt.subplots(
        1, len(metrics), figsize=(3.2 * len(metrics), 0.5 * len(methods) + 1.4), dpi=100, squeeze=False
    )
    for ax, metric in zip(axes[0], metrics):
        for k, method in enumerate(methods):
            s = scores(curves, method, metric)
            for offset, (interval, marker) in enumerate(((mean_interval(s), "o"), (iqm_interval(s), "s"))):
                y = k + 0.18 * (offset - 0.5)
                ax.errorbar(
                    interval.estimate,
                    y,
                    xerr=[[interval.estimate - interval.low], [interval.high - interval.estimate]],
                    fmt=marker,
                    color=f"C{offset}",
                    capsize=3,
                    label=("mean", "IQM")[offset] if k == 0 else None,
                )
        ax.set_yticks(range(len(methods)), methods)
        ax.set_title(METRICS_SHORT.get(metric, metric), fontsize=9)
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, bbox_inches="tight", format="png")
    plt.close(fig)
    return Path(path)


def write_aggregates(out: Path, curves: list[Curve], paper: dict | None = None) -> dict[str, Path]:
    """``aggregates.md`` (aggregate and improvement tables), ``intervals.png`` and, where two
    methods that one of the paper's questions compares are present, ``questions.md`` (the
    answers; ``paper``: its Table A3 rows of the task, for the direction each claim takes)."""
    text = aggregate_table(curves) + "\n" + improvement_table(curves)
    paths = {
        "aggregates": write_text_atomic(out / "aggregates.md", text),
        "intervals": plot_intervals(out / "intervals.png", curves),
    }
    questions = questions_table(curves, paper)
    if questions:
        paths["questions"] = write_text_atomic(out / "questions.md", questions)
    return paths


def plot_curves(path: Path, curves: list[Curve], title: str = "") -> Path:
    """One panel per tool, one line per method (mean over seeds, shaded std): the evaluation
    curve against updates where there is one, else the exploration returns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(c.method for c in curves))
    tools = list(dict.fromkeys(c.tool for c in curves))
    cols = min(5, len(tools))
    rows = -(-len(tools) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), dpi=100, squeeze=False, sharex=True)
    colors = plt.get_cmap("tab10")
    for ax, tool in zip(axes.flat, tools):
        for k, method in enumerate(methods):
            same = [c for c in curves if c.tool == tool and c.method == method]
            if not same:
                continue
            evaluated = all(c.eval_returns for c in same)
            runs = [c.eval_returns if evaluated else c.returns for c in same]
            length = min(len(r) for r in runs)
            data = np.array([r[:length] for r in runs])
            x = np.array(same[0].eval_updates[:length]) if evaluated else np.arange(length)
            mean, std = data.mean(0), data.std(0)
            ax.plot(x, mean, color=colors(k), label=method)
            ax.fill_between(x, mean - std, mean + std, color=colors(k), alpha=0.2)
        ax.set_title(tool, fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(tools) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("adaptation updates")
    for ax in axes[:, 0]:
        ax.set_ylabel("return (paper units)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(methods), bbox_to_anchor=(0.5, 1.0 + 0.02 / rows))
    if title:
        fig.suptitle(title, y=1.0 + 0.08 / rows)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_training(path: Path, run_dirs: list[Path]) -> Path:
    """Running-average training return against environment transitions, one line per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    for run_dir in run_dirs:
        with open(run_dir / "metrics.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        if rows:
            ax.plot(
                [int(r["transitions"]) for r in rows],
                [float(r["train/running_return"]) for r in rows],
                label=run_dir.name,
            )
    ax.set_xlabel("environment transitions")
    ax.set_ylabel("running-average return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def results_table_command(make_table, csv_files: list[Path], out: Path | None = None) -> int:
    """The shared end of the scripts that compare results.csv files (scripts/): a missing
    file or one that is not a results.csv is a one-line error and exit status 2; otherwise
    the table ``make_table()`` returns is printed and, with ``out``, written."""
    for path in csv_files:
        if not path.is_file():
            print(f"error: no such results file: {path}", file=sys.stderr)
            return 2
    try:
        table = make_table()
    except (KeyError, ValueError) as exc:
        print(f"error: cannot read the results files ({type(exc).__name__}: {exc}): give results.csv", file=sys.stderr)
        return 2
    print(table)
    if out:
        write_text_atomic(out, table + "\n")
    return 0


def combine_reports(dirs: list[Path], out: Path, title: str = "", task: str | None = None) -> dict[str, Path]:
    """One table, curves plot and results.csv from the ``results.csv`` of several experiments or
    evaluations (say, an experiment and its ablations), given as their folders or as the CSV
    files themselves (such as those under docs/results/). A curve found twice is an error.
    ``task``: puts the paper's Table A3 rows of that task beneath the table and gives the
    paper's direction to the questions' answers."""
    curves: list[Curve] = []
    seen: dict[tuple, Path] = {}
    for directory in dirs:
        path = Path(directory) if Path(directory).is_file() else Path(directory) / "results.csv"
        if not path.is_file():
            raise EvaluationError(
                f"{directory} has no results.csv: run 'atla-ms experiment' or 'atla-ms evaluate' there first"
                if Path(directory).suffix != ".csv"
                else f"no such results file: {directory}"
            )
        for c in read_results_csv(path):
            key = (c.method, c.train_seed, c.eval_seed, c.tool)
            if key in seen:
                raise EvaluationError(
                    f"{seen[key]} and {directory} both hold {c.method} "
                    f"(train seed {c.train_seed}, eval seed {c.eval_seed}) "
                    f"on {c.tool}: give each result once"
                )
            seen[key] = Path(directory)
            curves.append(c)
    if len({bool(c.eval_returns) for c in curves}) > 1:
        raise EvaluationError(
            "these results mix the first cut's protocol (exploration returns only, in the envs' normalised "
            "units) with evaluation episodes (paper units); evaluate the older runs again with 'atla-ms evaluate'"
        )
    out.mkdir(parents=True, exist_ok=True)
    paper = paper_table(task) if task else None
    return {
        "table": write_text_atomic(out / "table.md", markdown_table(curves, "best", paper)),
        "final": write_text_atomic(out / "table_final.md", markdown_table(curves, "final")),
        "first": write_text_atomic(out / "table_first.md", markdown_table(curves, "first")),
        **write_aggregates(out, curves, paper),
        "results": write_results_csv(out / "results.csv", curves),
        "curves": plot_curves(out / "curves.png", curves, title),
    }
