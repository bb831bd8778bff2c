"""How well each method does on each training tool at the end of training, from the replay
each run saved (docs/results.md, "Training returns per tool").

A run's saved replay holds its last episodes with their tools and rewards: the meta buffer
of ATLA and AT (the inner loop's episodes), the whole replay of the multi-task baselines.
Per run and tool this takes the mean return of the tool's episodes among the run's last
``--last`` episodes, then the mean over a method's seeds; these are stochastic training
episodes, not the deterministic evaluation. Beside each tool, the longest side of its
bounding box, and per method the correlation of its returns with that size (with a 95%
bootstrap interval over the tools).

Usage (one CSV row per method, seed and tool; the table on stdout)::

    python scripts/training_returns_per_tool.py OUT.csv RUN_DIR... [--last 1000]
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import trimesh
from tqdm import tqdm

from atla_ms.atomic import write_text_atomic
from atla_ms.eval.protocol import method_label
from atla_ms.learners import Run
from atla_ms.tools import get_tool


def rows_of(run_dir: Path, last: int) -> list[dict]:
    """One row per tool of the run's last ``last`` replay episodes; none when it saved no replay
    (trained with save_buffers off, or without the meta buffer, which keeps no episodes)."""
    run = Run.open(run_dir)
    episodes = list(run.saved_replay().episodes)[-last:]
    returns: dict[str, list[float]] = defaultdict(list)
    for episode in episodes:
        returns[episode.tool].append(episode.episode_return)
    config = run.config
    label = method_label(config)  # as its curves are labelled
    return [
        {"method": label, "seed": config.seed, "tool": tool, "episodes": len(r), "mean_return": np.mean(r)}
        for tool, r in sorted(returns.items())
    ]


def longest_side(tool: str) -> float:
    """The longest side of the tool's visual mesh's bounding box, in metres."""
    return float(np.max(trimesh.load(get_tool(tool).visual_path, force="mesh").extents))


def correlation(x: list[float], y: list[float], resamples: int = 10_000) -> tuple[float, float, float]:
    """Pearson's r with a 95% bootstrap interval over the tools (resampled with replacement)."""
    x, y, rng = np.asarray(x), np.asarray(y), np.random.default_rng(0)
    picks = (rng.integers(0, len(x), len(x)) for _ in range(resamples))
    boot = [np.corrcoef(x[i], y[i])[0, 1] for i in picks if np.ptp(x[i]) > 0]
    low, high = np.percentile(boot, [2.5, 97.5])
    return float(np.corrcoef(x, y)[0, 1]), float(low), float(high)


def table(rows: list[dict]) -> str:
    """Tools down (with their longest side), methods across: the mean over seeds of each run's
    mean return; below, each method's correlation of that return with the tool's size, with
    its 95% interval over the tools."""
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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path, help="CSV to write")
    parser.add_argument("runs", type=Path, nargs="+", help="trained run folders")
    parser.add_argument("--last", type=int, default=1000, help="episodes at the end of each run's replay")
    args = parser.parse_args(argv)
    if args.last < 1:
        parser.error(f"--last must be 1 or more, not {args.last}")
    missing = [str(r) for r in args.runs if not (r / "config.json").is_file()]
    if missing:
        parser.error(f"not a trained run (no config.json): {', '.join(missing)}")
    per_run = {run_dir: rows_of(run_dir, args.last) for run_dir in tqdm(args.runs, desc="runs", unit="run")}
    empty = [str(run_dir) for run_dir, rows in per_run.items() if not rows]
    if empty:
        parser.error(
            f"no saved replay episodes in {', '.join(empty)} (a run trained without the meta buffer, "
            "or with save_buffers off, keeps none): leave them out"
        )
    rows = [row for rows in per_run.values() for row in rows]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(args.out, text.getvalue())
    sys.stdout.write(table(rows))


if __name__ == "__main__":
    main()
