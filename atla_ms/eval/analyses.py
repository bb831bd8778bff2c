"""The analyses behind docs/results/ that compare results files or read training runs, each an
``atla-ms report`` subcommand returning a Markdown table:

- :func:`compare_protocols`: the same runs adapted with two protocols, paired by (tool, seed);
- :func:`ablation_per_tool`: a method against itself with an ablation, per test tool;
- :func:`training_rows`, :func:`plot_training_rows`: several runs' training curves in one CSV
  and plot;
- :func:`training_returns_per_tool`: each method's return on each training tool, from the
  replay its runs saved, against the tool's size.

Intervals are 95% stratified-bootstrap intervals over (tool, seed) pairs, seeds resampled
within tools (:mod:`atla_ms.eval.statistics`).
"""

from __future__ import annotations

import csv
import io
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import EvaluationError
from atla_ms.eval.curves import Curve
from atla_ms.eval.plots import save_png
from atla_ms.eval.statistics import Scores, signed_mean
from atla_ms.learners.ablations import label, trained_ablations
from atla_ms.learners.adaptation import METRICS_SHORT
from atla_ms.learners.logger import METRICS_FILE, read_metrics
from atla_ms.learners.run import Run


def _by_run(curves: list[Curve]) -> dict[str, dict[tuple[str, int], Curve]]:
    """label -> (tool, training seed) -> curve (the first adaptation seed). Keyed by the report
    row's label (the method and its ablations), which an adaptation variant of the same runs
    shares: it is compared with them."""
    out: dict[str, dict[tuple[str, int], Curve]] = {}
    for c in curves:
        if c.eval_seed == 0 and c.eval_returns:
            out.setdefault(c.label, {})[(c.tool, c.train_seed)] = c
    return out


def compare_protocols(base: list[Curve], variant: list[Curve]) -> str:
    """Per report row the two share: zero-shot and final rewards, how many pairs end below
    their zero-shot reward, and the variant's paired difference from the base at the end and
    over the curve."""
    base_runs, variant_runs = _by_run(base), _by_run(variant)
    rows = [
        "| method | pairs | zero-shot, base / variant | final, base | final, variant | final < zero-shot, base "
        "| final < zero-shot, variant | variant - base, final (paired) "
        "| variant - base, mean over the curve (paired) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for method in base_runs:
        pairs = sorted(set(base_runs[method]) & set(variant_runs.get(method, {})))
        if not pairs:
            continue
        b, v = [base_runs[method][k] for k in pairs], [variant_runs[method][k] for k in pairs]
        n = len(pairs)

        def mean(cs, metric):
            return sum(getattr(c, metric) for c in cs) / len(cs)

        def below(cs):
            return sum(c.final < c.first for c in cs)

        rows.append(
            f"| {method} | {n} | {mean(b, 'first'):.2f} / {mean(v, 'first'):.2f} | {mean(b, 'final'):.2f} "
            f"| {mean(v, 'final'):.2f} | {below(b)}/{n} | {below(v)}/{n} "
            f"| {signed_mean({k: y.final - x.final for k, x, y in zip(pairs, b, v)})} "
            f"| {signed_mean({k: y.mean - x.mean for k, x, y in zip(pairs, b, v)})} |"
        )
    if len(rows) == 2:
        raise EvaluationError("the two results share no method, tool and seed with evaluation curves: nothing to pair")
    return "\n".join(rows) + "\n"


def _first_seed_scores(curves: list[Curve], row: str, metric: str) -> Scores:
    return {(c.tool, c.train_seed): getattr(c, metric) for c in curves if c.label == row and c.eval_seed == 0}


def ablation_per_tool(base: list[Curve], ablation: list[Curve], method: str = "atla", metric: str = "best") -> str:
    """Per test tool: the mean over training seeds of the method and of its ablation, the
    relative change (as the paper's Sec. 5 percentages), and on how many seeds the ablation is
    below; the last row pools the tools with the paired difference's interval."""
    ablated = sorted({c.label for c in ablation if c.method == method and c.ablations})
    if len(ablated) != 1:
        raise EvaluationError(
            f"expected one ablation of {method} in the ablation file, found {sorted({c.label for c in ablation})}"
        )
    plain, other = _first_seed_scores(base, label(method), metric), _first_seed_scores(ablation, ablated[0], metric)
    pairs = sorted(set(plain) & set(other))
    if not pairs:
        raise EvaluationError(f"the base results have no {method} run on the tools and seeds of the ablation's")

    def change(b: float, v: float) -> str:
        return f"{100 * (v - b) / b:+.0f}%" if b > 0 else "n/a"

    rows = [
        f"| tool, {METRICS_SHORT.get(metric, metric)} | {method} | {ablated[0]} | change "
        "| seeds where the ablation is below | pooled |",
        "|---|---|---|---|---|---|",
    ]
    for tool in sorted({t for t, _ in pairs}):
        keys = [k for k in pairs if k[0] == tool]
        b, v = np.mean([plain[k] for k in keys]), np.mean([other[k] for k in keys])
        below = sum(other[k] < plain[k] for k in keys)
        rows.append(f"| {tool} | {b:.2f} | {v:.2f} | {change(b, v)} | {below}/{len(keys)} | |")
    b, v = np.mean([plain[k] for k in pairs]), np.mean([other[k] for k in pairs])
    below = sum(other[k] < plain[k] for k in pairs)
    rows.append(
        f"| all {len({t for t, _ in pairs})} tools | {b:.2f} | {v:.2f} | {change(b, v)} | {below}/{len(pairs)} "
        f"| paired difference {signed_mean({k: other[k] - plain[k] for k in pairs})} |"
    )
    return "\n".join(rows) + "\n"


# --- training curves ----------------------------------------------------------------------------

TRAINING_FIELDS = ("run", "iteration", "transitions", "running_return")


def training_rows(run_dirs: list[Path]) -> list[dict]:
    """One row per run and iteration, from each run's ``metrics.csv``."""
    rows = []
    for run_dir in run_dirs:
        logged = read_metrics(run_dir)
        if logged is None:
            raise EvaluationError(f"{run_dir} has no {METRICS_FILE}: give run folders that were trained")
        for r in logged:
            rows.append(
                {
                    "run": Path(run_dir).name,
                    "iteration": int(r["iteration"]),
                    "transitions": int(r["transitions"]),
                    "running_return": float(r["train/running_return"]),
                }
            )
    return rows


def read_training_csv(path: Path) -> list[dict]:
    try:
        with Path(path).open(newline="") as f:
            return [
                {**r, "transitions": int(r["transitions"]), "running_return": float(r["running_return"])}
                for r in csv.DictReader(f)
            ]
    except (KeyError, ValueError, TypeError) as exc:
        raise EvaluationError(f"{path} is not a training-curves CSV ({exc}): give one this command wrote") from None


def plot_training_rows(path: Path, rows: list[dict]) -> Path:
    """One line per run, coloured by its group (the run's name less ``-seedN``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def group(run: str) -> str:
        return re.sub(r"-seed\d+$", "", run)

    groups = list(dict.fromkeys(group(r["run"]) for r in rows))
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    labelled = set()
    for run in dict.fromkeys(r["run"] for r in rows):
        mine = [r for r in rows if r["run"] == run]
        g = group(run)
        ax.plot(
            [r["transitions"] for r in mine],
            [r["running_return"] for r in mine],
            color=f"C{groups.index(g)}",
            alpha=0.8,
            label=None if g in labelled else g,
        )
        labelled.add(g)
    ax.set_xlabel("environment transitions")
    ax.set_ylabel("running-average training return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_png(fig, path)


# --- training returns per tool -----------------------------------------------------------------


def replay_rows(run_dir: Path, last: int) -> list[dict]:
    """One row per tool of the run's last ``last`` saved replay episodes; none when it saved
    none (trained with save_buffers off, or without the meta buffer, which keeps no episodes)."""
    run = Run.open(run_dir)
    returns: dict[str, list[float]] = defaultdict(list)
    for episode in list(run.saved_replay().episodes)[-last:]:
        returns[episode.tool].append(episode.episode_return)
    row = label(run.config.method, trained_ablations(run.config))
    return [
        {"method": row, "seed": run.config.seed, "tool": tool, "episodes": len(r), "mean_return": float(np.mean(r))}
        for tool, r in sorted(returns.items())
    ]


def longest_side(tool: str) -> float:
    """The longest side of the tool's visual mesh's bounding box, in metres."""
    import trimesh

    from atla_ms.tools import get_tool

    return float(np.max(trimesh.load(get_tool(tool).visual_path, force="mesh").extents))


def correlation(x: list[float], y: list[float], resamples: int = 10_000) -> tuple[float, float, float]:
    """Pearson's r with a 95% bootstrap interval over the tools (resampled with replacement)."""
    x, y, rng = np.asarray(x), np.asarray(y), np.random.default_rng(0)
    picks = (rng.integers(0, len(x), len(x)) for _ in range(resamples))
    boot = [np.corrcoef(x[i], y[i])[0, 1] for i in picks if np.ptp(x[i]) > 0 and np.ptp(y[i]) > 0]
    low, high = np.percentile(boot, [2.5, 97.5])
    return float(np.corrcoef(x, y)[0, 1]), float(low), float(high)


def training_returns_per_tool(rows: list[dict]) -> str:
    """Tools down (with their longest side), methods across: the mean over seeds of each run's
    mean return; below, each method's correlation of that return with the tool's size."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    tools = sorted({r["tool"] for r in rows})
    cell: dict[tuple[str, str], list[float]] = defaultdict(list)
    for r in rows:
        cell[(r["tool"], r["method"])].append(float(r["mean_return"]))
    size = {tool: longest_side(tool) for tool in tools}
    lines = ["| tool | longest side (m) | " + " | ".join(methods) + " |", "|---|---|" + "---|" * len(methods)]
    for tool in tools:
        values = [f"{np.mean(cell[(tool, m)]):.2f}" if cell[(tool, m)] else "-" for m in methods]
        lines.append(f"| {tool} | {size[tool]:.3f} | " + " | ".join(values) + " |")
    means, correlations = [], []
    for m in methods:
        shared = [t for t in tools if cell[(t, m)]]
        means.append(f"**{np.mean([np.mean(cell[(t, m)]) for t in shared]):.2f}**")
        r, low, high = correlation([size[t] for t in shared], [np.mean(cell[(t, m)]) for t in shared])
        correlations.append(f"{r:+.2f} [{low:+.2f}, {high:+.2f}]")
    lines.append("| **mean over tools** | | " + " | ".join(means) + " |")
    lines.append("| correlation with the longest side [95% over tools] | | " + " | ".join(correlations) + " |")
    return "\n".join(lines) + "\n"


def write_rows_csv(path: Path, rows: list[dict], fields: tuple[str, ...] | None = None) -> Path:
    """``rows`` as a CSV, written whole or not at all (``fields``: the columns, by default the
    first row's keys)."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(fields or rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return write_text_atomic(path, text.getvalue())


def read_rows_csv(path: Path) -> list[dict]:
    with Path(path).open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"method", "tool", "mean_return"} <= set(rows[0]):
        raise EvaluationError(f"{path} is not a per-tool training CSV (method, seed, tool, episodes, mean_return)")
    return rows
