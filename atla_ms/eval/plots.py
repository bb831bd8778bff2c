"""Pictures of results: adaptation curves per tool, the interval plot of the aggregates, and
training curves. Written atomically, so a stopped report leaves no half-written PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from atla_ms.atomic import atomic_file
from atla_ms.eval.curves import Curve, labels, scores
from atla_ms.eval.statistics import iqm_interval, mean_interval
from atla_ms.learners.adaptation import METRICS_SHORT


def save_png(fig, path: Path) -> Path:
    """Lay the figure out, write it atomically (its folder made) and free it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, bbox_inches="tight", format="png")
    plt.close(fig)
    return Path(path)


def plot_intervals(
    path: Path, curves: list[Curve], metrics: tuple[str, ...] = ("best", "first", "final", "mean")
) -> Path:
    """Mean and IQM per method and metric with their 95% intervals, one panel per metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = labels(curves)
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
    return save_png(fig, path)


def plot_curves(path: Path, curves: list[Curve], title: str = "") -> Path:
    """One panel per tool, one line per report row (mean over seeds, shaded std): the
    evaluation curve against the rounds done where there is one, else the exploration
    returns per round."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = labels(curves)
    tools = list(dict.fromkeys(c.tool for c in curves))
    cols = min(5, len(tools))
    rows = -(-len(tools) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), dpi=100, squeeze=False, sharex=True)
    colors = plt.get_cmap("tab10")
    for ax, tool in zip(axes.flat, tools):
        for k, method in enumerate(methods):
            same = [c for c in curves if c.tool == tool and c.label == method]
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
        ax.set_xlabel("adaptation rounds done")
    for ax in axes[:, 0]:
        ax.set_ylabel("return (paper units)")
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper center", ncol=len(methods), bbox_to_anchor=(0.5, 1.0 + 0.02 / rows))
    if title:
        fig.suptitle(title, y=1.0 + 0.08 / rows)
    return save_png(fig, path)


def plot_training(path: Path, runs: dict[str, dict[str, list]]) -> Path:
    """Running-average training return against environment transitions, one line per run
    (``runs``: name -> its ``transitions`` and ``running_return``, as a ledger keeps them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    for name, curve in runs.items():
        if curve["transitions"]:
            ax.plot(curve["transitions"], curve["running_return"], label=name)
    ax.set_xlabel("environment transitions")
    ax.set_ylabel("running-average return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_png(fig, path)
