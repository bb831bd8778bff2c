"""A report folder from curves: ``results.csv``, the tables (the paper's metric laid out like
Table A3, final and zero-shot rewards), the aggregates with 95% intervals, the answers to the
paper's questions, the curves and intervals plots, and ``report.md`` holding them in one page.

A report is made only of complete results: every report row has curves on the same tools,
the same seeds on each tool, and the same evaluation points (:func:`check_complete`).
"""

from __future__ import annotations

from pathlib import Path

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import EvaluationError
from atla_ms.eval.curves import Curve, labels
from atla_ms.eval.plots import plot_curves, plot_intervals
from atla_ms.eval.questions import questions_table
from atla_ms.eval.results_file import read_results_csv, write_results_csv
from atla_ms.eval.tables import adaptation_table, aggregate_table, improvement_table, markdown_table, paper_table

NOTES = "notes.md"
"""A report folder's hand-written commentary, which ``report.md`` shows under its title."""


def incomplete(curves: list[Curve]) -> list[str]:
    """What keeps ``curves`` from being a complete result, one line per gap: a report row
    without curves on a tool the others have, or a curve with fewer evaluation points or
    rounds than the longest."""
    tools = list(dict.fromkeys(c.tool for c in curves))
    gaps = []
    for row in labels(curves):
        mine = [c for c in curves if c.label == row]
        missing = [t for t in tools if not any(c.tool == t for c in mine)]
        if missing:
            gaps.append(f"{row}: no curve on {', '.join(missing)}")
        for seeds in {(c.train_seed, c.eval_seed) for c in mine}:
            lacking = [
                t
                for t in tools
                if t not in missing and not any((c.train_seed, c.eval_seed) == seeds and c.tool == t for c in mine)
            ]
            if lacking:
                gaps.append(f"{row}, train seed {seeds[0]}, eval seed {seeds[1]}: no curve on {', '.join(lacking)}")
    points = max((len(c.eval_updates) for c in curves), default=0)
    rounds = max((len(c.returns) for c in curves), default=0)
    for c in curves:
        if len(c.eval_updates) < points or len(c.returns) < rounds:
            gaps.append(
                f"{c.label}, train seed {c.train_seed}, {c.tool}: {len(c.eval_updates)} of {points} evaluation points, "
                f"{len(c.returns)} of {rounds} rounds"
            )
    return gaps


def check_complete(curves: list[Curve], where: str, allow_incomplete: bool = False) -> list[str]:
    """Refuses incomplete results, naming the gaps; with ``allow_incomplete`` returns them instead."""
    if not curves:
        raise EvaluationError(f"{where} holds no curves: nothing to report")
    gaps = incomplete(curves)
    if gaps and not allow_incomplete:
        shown = "; ".join(gaps[:4]) + (f"; and {len(gaps) - 4} more" if len(gaps) > 4 else "")
        raise EvaluationError(
            f"{where} is incomplete ({shown}): finish those runs, or pass --allow-incomplete to mark it instead"
        )
    return gaps


def write_aggregates(out: Path, curves: list[Curve], paper: dict | None = None) -> dict[str, Path]:
    """``aggregates.md`` (aggregate, adaptation and improvement tables), ``intervals.png`` and, where two
    methods that one of the paper's questions compares are present, ``questions.md`` (the
    answers; ``paper``: its Table A3 rows of the task, for the direction each claim takes)."""
    text = aggregate_table(curves) + "\n" + adaptation_table(curves) + "\n" + improvement_table(curves)
    paths = {
        "aggregates": write_text_atomic(out / "aggregates.md", text),
        "intervals": plot_intervals(out / "intervals.png", curves),
    }
    questions = questions_table(curves, paper)
    if questions:
        paths["questions"] = write_text_atomic(out / "questions.md", questions)
    return paths


def write_tables(
    out: Path, curves: list[Curve], title: str = "", task: str | None = None, gaps=(), preamble=()
) -> dict[str, Path]:
    """The report folder of ``curves`` (see the module's docstring). ``task``: puts the paper's
    Table A3 rows of that task beneath the table and gives the paper's direction to the
    questions' answers. ``gaps``: what :func:`incomplete` found, written at the top;
    ``preamble``: lines that open ``report.md``."""
    out.mkdir(parents=True, exist_ok=True)
    paper = paper_table(task) if task else None
    paths = {
        "table": write_text_atomic(out / "table.md", markdown_table(curves, "best", paper)),
        "final": write_text_atomic(out / "table_final.md", markdown_table(curves, "final")),
        "first": write_text_atomic(out / "table_first.md", markdown_table(curves, "first")),
        **write_aggregates(out, curves, paper),
        "results": write_results_csv(out / "results.csv", curves),
        "curves": plot_curves(out / "curves.png", curves, title),
    }
    paths["report"] = write_page(out / "report.md", curves, paths, title, gaps, preamble)
    return paths


def write_page(path: Path, curves: list[Curve], paths: dict[str, Path], title: str, gaps=(), preamble=()) -> Path:
    """``report.md``: the tables and pictures of a report folder in one page."""
    mean = markdown_table(curves, "mean")
    notes = path.parent / NOTES
    lines = [f"# {title or 'Adaptation to new tools'}", "", *preamble]
    if notes.is_file():  # the folder's commentary, written by hand beside what this writes
        lines += [notes.read_text().strip(), ""]
    if gaps:
        lines += ["**Incomplete:** " + "; ".join(gaps), ""]
    lines += [
        "Rewards in the paper's units; per-tool cells: mean ± population SD (ddof 0) over seeds; aggregates: "
        "over (test tool, training seed) with 95% stratified-bootstrap intervals.",
        "",
        "## Aggregates",
        "",
        paths["aggregates"].read_text(),
        "![intervals](intervals.png)",
        "",
    ]
    if "questions" in paths:
        lines += ["## The paper's questions (P(X > Y) on the paper's metric)", "", paths["questions"].read_text()]
    lines += [
        "## Highest reward reached during adaptation (the paper's metric)",
        "",
        "Rows `paper: ...` are the paper's Table A3 for the same task (rgb observations, 1000 meta iterations).",
        "",
        paths["table"].read_text(),
        "## Reward after the last round",
        "",
        paths["final"].read_text(),
        "## Zero-shot reward, before any update",
        "",
        paths["first"].read_text(),
        "## Mean over the adaptation curve",
        "",
        mean,
        "![adaptation curves](curves.png)",
    ]
    return write_text_atomic(path, "\n".join(lines) + "\n")


def read_results(sources: list[Path]) -> list[Curve]:
    """The curves of several ``results.csv`` (given as files or as the folders holding them);
    a curve found twice, or a mix of the first cut's protocol with evaluation episodes, is an error."""
    curves: list[Curve] = []
    seen: dict[tuple, Path] = {}
    for source in sources:
        path = Path(source) if Path(source).is_file() else Path(source) / "results.csv"
        if not path.is_file():
            raise EvaluationError(
                f"{source} has no results.csv: run 'atla-ms experiment' or 'atla-ms evaluate' there first"
                if Path(source).suffix != ".csv"
                else f"no such results file: {source}"
            )
        for c in read_results_csv(path):
            key = (c.label, c.train_seed, c.eval_seed, c.tool)
            if key in seen:
                raise EvaluationError(
                    f"{seen[key]} and {source} both hold {c.label} (train seed {c.train_seed}, eval seed "
                    f"{c.eval_seed}) on {c.tool}: give each result once"
                )
            seen[key] = Path(source)
            curves.append(c)
    if len({bool(c.eval_returns) for c in curves}) > 1:
        raise EvaluationError(
            "these results mix the first cut's protocol (exploration returns only, in the envs' normalised "
            "units) with evaluation episodes (paper units); evaluate the older runs again with 'atla-ms evaluate'"
        )
    return curves
