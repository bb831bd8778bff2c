"""Reports computed from adaptation curves: results.csv, a Markdown table laid out like the
paper's Table A3 (methods x test tools), and adaptation-curve plots."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from atla_ms.errors import EvaluationError
from atla_ms.eval.protocol import Curve, summarize


def write_results_csv(path: Path, curves: list[Curve]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["method", "train_seed", "eval_seed", "tool", "iteration", "return", "success"])
        for c in curves:
            for i, r in enumerate(c.returns):
                writer.writerow(
                    [
                        c.method,
                        c.train_seed,
                        c.eval_seed,
                        c.tool,
                        i + 1,
                        f"{r:.4f}",
                        f"{c.successes[i]:.3f}" if c.successes else "",
                    ]
                )
    return path


def read_results_csv(path: Path) -> list[Curve]:
    """The curves a ``results.csv`` holds (written by :func:`write_results_csv`)."""
    curves: dict[tuple, Curve] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["method"], int(row["train_seed"]), int(row["eval_seed"]), row["tool"])
            curve = curves.setdefault(key, Curve(*key, returns=[], successes=[]))
            curve.returns.append(float(row["return"]))
            if row["success"]:
                curve.successes.append(float(row["success"]))
    return list(curves.values())


def _mean_over_tools(curves: list[Curve], method: str, metric: str) -> tuple[float, float]:
    """Mean over tools of ``metric``, per (train, eval) seed; then mean and std over seeds."""
    per_seed: dict[tuple[int, int], list[float]] = {}
    for c in curves:
        if c.method == method:
            per_seed.setdefault((c.train_seed, c.eval_seed), []).append(getattr(c, metric))
    values = np.array([np.mean(v) for v in per_seed.values()])
    return float(values.mean()), float(values.std())


def markdown_table(curves: list[Curve], metric: str = "best") -> str:
    """Rows: methods; columns: tools, then the mean over tools; cells: mean ± std over seeds.
    The best mean of each column is in bold."""
    stats = summarize(curves)
    methods = list(dict.fromkeys(c.method for c in curves))
    tools = list(dict.fromkeys(c.tool for c in curves))
    columns = {
        t: {m: (stats[(m, t)][f"{metric}_mean"], stats[(m, t)][f"{metric}_std"]) for m in methods if (m, t) in stats}
        for t in tools
    }
    columns["mean"] = {m: _mean_over_tools(curves, m, metric) for m in methods}
    best = {name: max(mean for mean, _ in column.values()) for name, column in columns.items()}
    lines = ["| Method | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for method in methods:
        cells = []
        for name, column in columns.items():
            if method not in column:
                cells.append("-")
                continue
            mean, std = column[method]
            text = f"{mean:.1f} ± {std:.1f}"
            cells.append(f"**{text}**" if len(methods) > 1 and mean == best[name] else text)
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(path: Path, curves: list[Curve], title: str = "") -> Path:
    """One panel per tool, one line per method (mean over seeds, shaded std)."""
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
            runs = [c.returns for c in curves if c.tool == tool and c.method == method]
            if not runs:
                continue
            length = min(len(r) for r in runs)
            data = np.array([r[:length] for r in runs])
            x = np.arange(1, length + 1)
            mean, std = data.mean(0), data.std(0)
            ax.plot(x, mean, color=colors(k), label=method)
            ax.fill_between(x, mean - std, mean + std, color=colors(k), alpha=0.2)
        ax.set_title(tool, fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(tools) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("adaptation iteration")
    for ax in axes[:, 0]:
        ax.set_ylabel("episode return")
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


def combine_reports(dirs: list[Path], out: Path, title: str = "") -> dict[str, Path]:
    """One table, curves plot and results.csv from the ``results.csv`` of several experiments or
    evaluations (say, an experiment and its ablations). A curve found twice is an error."""
    curves: list[Curve] = []
    seen: dict[tuple, Path] = {}
    for directory in dirs:
        path = Path(directory) / "results.csv"
        if not path.is_file():
            raise EvaluationError(
                f"{directory} has no results.csv: run 'atla-ms experiment' or 'atla-ms evaluate' there first"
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
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(markdown_table(curves, "best"))
    (out / "table_final.md").write_text(markdown_table(curves, "final"))
    (out / "table_first.md").write_text(markdown_table(curves, "first"))
    return {
        "table": out / "table.md",
        "final": out / "table_final.md",
        "first": out / "table_first.md",
        "results": write_results_csv(out / "results.csv", curves),
        "curves": plot_curves(out / "curves.png", curves, title),
    }
