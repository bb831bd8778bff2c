"""``results.csv``: every curve of an experiment or evaluation, one row per adaptation round,
the file that reports, the committed results under docs/results/ and ``atla-ms report`` read.

Files written before the ``ablations`` column held a curve's label (``atla (no-meta-buffer)``)
in ``method``; they still read. A file cut off mid-row, or one without the columns, is an
error that names the problem rather than a report of what happens to be left.
"""

from __future__ import annotations

import csv
from pathlib import Path

from atla_ms.atomic import atomic_file
from atla_ms.errors import EvaluationError
from atla_ms.eval.curves import Curve
from atla_ms.learners.ablations import parse_label

COLUMNS = [
    "method", "ablations", "train_seed", "eval_seed", "tool", "iteration",
    "return", "success", "eval_return", "eval_success",
]  # fmt: skip
REQUIRED = {"method", "train_seed", "eval_seed", "tool", "iteration", "return", "success"}
SEPARATOR = ";"
"""Between the ablations of one curve."""


def write_results_csv(path: Path, curves: list[Curve]) -> Path:
    """One row per adaptation round and curve. ``return``/``success``: the round's exploration
    episodes; ``eval_return``/``eval_success``: the deterministic evaluation with the same
    weights (after ``iteration - 1`` rounds), where one was made. A last row, iteration
    B_nu + 1, holds the evaluation after the last round (with ``keep_best_round``, of the weights
    kept; eval.json's ``kept_round`` says which)."""
    with atomic_file(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for c in curves:
            evaluated = dict(zip(c.eval_updates, zip(c.eval_returns, c.eval_successes or [None] * len(c.eval_returns))))
            ablations = SEPARATOR.join(c.ablations)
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
                writer.writerow([c.method, ablations, c.train_seed, c.eval_seed, c.tool, i + 1, *explore, *evaluation])
    return Path(path)


def read_results_csv(path: Path) -> list[Curve]:
    """The curves a ``results.csv`` holds (also one written before evaluation episodes, or
    the ``ablations`` column, existed)."""
    curves: dict[tuple, Curve] = {}
    try:
        text = Path(path).read_text()
        if text and not text.endswith("\n"):  # every row written here ends its line
            raise EvaluationError(f"{path} ends in the middle of a row: the file is cut off or damaged; write it again")
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = REQUIRED - set(reader.fieldnames or ())
            if missing:
                raise EvaluationError(
                    f"{path} is not a results.csv of atla-ms: it lacks the column(s) {', '.join(sorted(missing))} "
                    "(give the results.csv an experiment or evaluation wrote)"
                )
            for row in reader:
                if None in row.values() or None in row:
                    raise EvaluationError(
                        f"{path} line {reader.line_num} has {'fewer' if None in row.values() else 'more'} fields "
                        "than the header: the file is cut off or damaged; write it again"
                    )
                if "ablations" in row:
                    method = row["method"]
                    ablations = tuple(a for a in row["ablations"].split(SEPARATOR) if a)
                else:
                    method, ablations = parse_label(row["method"])
                key = (method, int(row["train_seed"]), int(row["eval_seed"]), row["tool"], ablations)
                curve = curves.get(key)
                if curve is None:
                    curve = curves[key] = Curve(*key[:4], returns=[], successes=[], ablations=ablations)
                if row["return"]:
                    curve.returns.append(float(row["return"]))
                    if row["success"]:
                        curve.successes.append(float(row["success"]))
                if row.get("eval_return"):
                    curve.eval_updates.append(int(row["iteration"]) - 1)
                    curve.eval_returns.append(float(row["eval_return"]))
                    if row.get("eval_success"):
                        curve.eval_successes.append(float(row["eval_success"]))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise EvaluationError(f"{path} is not a readable CSV ({exc}): give a results.csv") from None
    except ValueError as exc:
        if isinstance(exc, EvaluationError):
            raise
        raise EvaluationError(f"{path} holds a value that is not a number ({exc}): the file is damaged") from None
    return list(curves.values())
