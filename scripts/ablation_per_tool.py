"""What an ablation does to each test tool, as the paper reports its ablations.

Reads the results.csv of a method's runs (from `atla-ms experiment`) and that of the same
method trained with an ablation (`atla-ms experiment --ablation ...`, whose rows are
labelled "METHOD (ABLATION)"), and prints, per test tool, the mean over training seeds of
each, the ablation's relative change (the paper's Sec. 5 figures are such percentages), and
on how many seeds the ablation is below. The last row pools the tools: the mean paired
difference with a 95% interval over the (tool, seed) pairs, seeds resampled within tools.
Pairs share the training seed and the evaluation starts. For an ablation trained anew
(`experiment --ablation`) they are two trainings, so the difference carries training noise;
for a description edit applied at adaptation (`evaluate --description-ablation`) they are
the same weights (docs/results.md, "The push ablations").

    python scripts/ablation_per_tool.py BASE.csv ABLATION.csv [--method atla] [--metric best] [--out TABLE.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from atla_ms.eval.protocol import Curve
from atla_ms.eval.report import read_results_csv, results_table_command
from atla_ms.eval.statistics import mean_interval
from atla_ms.learners.adaptation import METRICS_SHORT as METRICS


def _scores(curves: list[Curve], method: str, metric: str) -> dict[tuple[str, int], float]:
    """(tool, training seed) -> the metric, for the method's first adaptation seed."""
    return {(c.tool, c.train_seed): getattr(c, metric) for c in curves if c.method == method and c.eval_seed == 0}


def _ablated_method(curves: list[Curve], method: str) -> str:
    labels = sorted({c.method for c in curves if c.method.startswith(f"{method} (")})
    if len(labels) != 1:
        found = sorted({c.method for c in curves})
        raise SystemExit(f"error: expected one '{method} (ABLATION)' method in the ablation file, found {found}")
    return labels[0]


def _mean(values: list[float]) -> float:
    return sum(values) / len(values)


def _change(base: float, ablated: float) -> str:
    """Relative to the base, as the paper's percentages (n/a where the base is not positive)."""
    return f"{100 * (ablated - base) / base:+.0f}%" if base > 0 else "n/a"


def per_tool_table(base_csv: Path, ablation_csv: Path, method: str = "atla", metric: str = "best") -> str:
    ablation_curves = read_results_csv(ablation_csv)
    ablated = _ablated_method(ablation_curves, method)
    base, variant = _scores(read_results_csv(base_csv), method, metric), _scores(ablation_curves, ablated, metric)
    pairs = sorted(set(base) & set(variant))
    if not pairs:
        raise SystemExit(f"error: {base_csv} has no {method} run on the tools and seeds of {ablation_csv}")
    rows = [
        f"| tool, {METRICS[metric]} | {method} | {ablated} | change | seeds where the ablation is below | pooled |",
        "|---|---|---|---|---|---|",
    ]
    for tool in sorted({t for t, _ in pairs}):
        keys = [k for k in pairs if k[0] == tool]
        b, v = _mean([base[k] for k in keys]), _mean([variant[k] for k in keys])
        below = sum(variant[k] < base[k] for k in keys)
        rows.append(f"| {tool} | {b:.2f} | {v:.2f} | {_change(b, v)} | {below}/{len(keys)} | |")
    b, v = _mean([base[k] for k in pairs]), _mean([variant[k] for k in pairs])
    diff = mean_interval({k: variant[k] - base[k] for k in pairs})
    below = sum(variant[k] < base[k] for k in pairs)
    rows.append(
        f"| all {len({t for t, _ in pairs})} tools | {b:.2f} | {v:.2f} | {_change(b, v)} "
        f"| {below}/{len(pairs)} | paired difference {diff.estimate:+.2f} [{diff.low:+.2f}, {diff.high:+.2f}] |"
    )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="results.csv with the method's own runs")
    parser.add_argument("ablation", type=Path, help="results.csv of the method with the ablation")
    parser.add_argument("--method", default="atla", help="the method both files hold (default: atla)")
    parser.add_argument("--metric", default="best", choices=sorted(METRICS), help="(default: best, the paper's)")
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    return results_table_command(
        lambda: per_tool_table(args.base, args.ablation, args.method, args.metric), [args.base, args.ablation], args.out
    )


if __name__ == "__main__":
    sys.exit(main())
