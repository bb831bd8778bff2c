"""Does an Alg. 2 variant change what adaptation does to the same trained policies?

Reads two results.csv files of the same runs (from `atla-ms experiment` or `atla-ms
evaluate`), one adapted with the base protocol and one with a variant, on the same
evaluation starts, and compares them per method, paired by (test tool, training seed):
the zero-shot and final rewards, how many pairs end below their zero-shot reward, and the
variant's paired difference from the base at the end and over the curve (95% intervals
over the pairs, seeds resampled within tools; docs/results.md, "Adaptation that unlearns").

    python scripts/compare_protocols.py BASE.csv VARIANT.csv [--out TABLE.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from atla_ms.eval.protocol import Curve
from atla_ms.eval.report import read_results_csv, results_table_command
from atla_ms.eval.statistics import Scores, mean_interval

HEADER = (
    "| method | pairs | zero-shot, base / variant | final, base | final, variant "
    "| final < zero-shot, base | final < zero-shot, variant "
    "| variant - base, final (paired) | variant - base, mean over the curve (paired) |\n"
    "|---|---|---|---|---|---|---|---|---|"
)


def _by_run(curves: list[Curve]) -> dict[str, dict[tuple[str, int], Curve]]:
    """method -> (tool, training seed) -> curve (the first adaptation seed)."""
    out: dict[str, dict[tuple[str, int], Curve]] = {}
    for c in curves:
        if c.eval_seed == 0 and c.eval_returns:
            out.setdefault(c.method, {})[(c.tool, c.train_seed)] = c
    return out


def _mean(curves: list[Curve], metric: str) -> float:
    return sum(getattr(c, metric) for c in curves) / len(curves)


def _below_start(curves: list[Curve]) -> int:
    """How many curves end below their zero-shot reward."""
    return sum(c.final < c.first for c in curves)


def _signed(scores: Scores) -> str:
    i = mean_interval(scores)
    return f"{i.estimate:+.2f} [{i.low:+.2f}, {i.high:+.2f}]"


def compare(base_csv: Path, variant_csv: Path) -> str:
    """The table, one row per method the two files share."""
    base, variant = _by_run(read_results_csv(base_csv)), _by_run(read_results_csv(variant_csv))
    shared = [m for m in base if m in variant]
    if not shared:
        raise SystemExit(f"error: {base_csv} and {variant_csv} share no method with evaluation curves")
    rows = [HEADER]
    for method in shared:
        pairs = sorted(set(base[method]) & set(variant[method]))
        if not pairs:
            print(f"note: {method} has no (tool, seed) in both files; left out", file=sys.stderr)
            continue
        b, v = [base[method][k] for k in pairs], [variant[method][k] for k in pairs]
        n = len(pairs)
        rows.append(
            f"| {method} | {n} | {_mean(b, 'first'):.2f} / {_mean(v, 'first'):.2f} | {_mean(b, 'final'):.2f} "
            f"| {_mean(v, 'final'):.2f} | {_below_start(b)}/{n} | {_below_start(v)}/{n} "
            f"| {_signed({k: y.final - x.final for k, x, y in zip(pairs, b, v)})} "
            f"| {_signed({k: y.mean - x.mean for k, x, y in zip(pairs, b, v)})} |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path, help="results.csv adapted with the base protocol")
    parser.add_argument("variant", type=Path, help="results.csv of the same runs adapted with the variant")
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    return results_table_command(lambda: compare(args.base, args.variant), [args.base, args.variant], args.out)


if __name__ == "__main__":
    sys.exit(main())
