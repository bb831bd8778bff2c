"""``atla-ms report``: the report folder of results files (``tables``), and the analyses that
docs/results/ quote, each printing a Markdown table (``--out`` also writes it)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro

from atla_ms.choices import TaskName
from atla_ms.cli import Command
from atla_ms.errors import UserError


def _emit(table: str, out: Path | None) -> int:
    from atla_ms.atomic import write_text_atomic

    print(table, end="")
    if out is not None:
        print(f"wrote {write_text_atomic(out, table)}")
    return 0


@dataclass(frozen=True)
class Tables:
    sources: tyro.conf.Positional[tuple[Path, ...]]
    """Folders holding a results.csv (experiment reports, RUN_DIR/eval), or such CSV files themselves."""
    out: Path
    """Folder for report.md, table.md (best), table_final.md, table_first.md, aggregates, results.csv, curves."""
    title: str = ""
    """Title of the page and of the curves plot."""
    task: TaskName | None = None
    """The task the results are on: adds the paper's Table A3 rows and its direction for each question."""
    allow_incomplete: bool = False
    """Report results whose curves lack tools or evaluation points, marked as such (default: refuse)."""


def tables(o: Tables) -> int:
    from atla_ms.eval.report import check_complete, read_results, write_tables

    if not o.sources:
        raise UserError("give one or more results.csv files or the folders holding them")
    curves = read_results(list(o.sources))
    gaps = check_complete(curves, ", ".join(map(str, o.sources)), o.allow_incomplete)
    paths = write_tables(o.out, curves, o.title, o.task, gaps)
    print(Path(paths["table"]).read_text())
    if "questions" in paths:
        print(Path(paths["questions"]).read_text())
    for key in ("report", "final", "first", "aggregates", "questions", "results", "curves", "intervals"):
        if key in paths:
            print(f"{key}: {paths[key]}")
    return 0


@dataclass(frozen=True)
class Compare:
    base: tyro.conf.Positional[Path]
    """results.csv adapted with the base protocol."""
    variant: tyro.conf.Positional[Path]
    """results.csv of the same runs adapted with the variant."""
    out: Path | None = None


def compare(o: Compare) -> int:
    from atla_ms.eval.analyses import compare_protocols
    from atla_ms.eval.report import read_results

    return _emit(compare_protocols(read_results([o.base]), read_results([o.variant])), o.out)


@dataclass(frozen=True)
class Ablation:
    base: tyro.conf.Positional[Path]
    """results.csv with the method's own runs."""
    ablation: tyro.conf.Positional[Path]
    """results.csv of the method with the ablation."""
    method: str = "atla"
    metric: str = "best"
    """best (the paper's), first (zero-shot), final or mean."""
    out: Path | None = None


def ablation(o: Ablation) -> int:
    from atla_ms.eval.analyses import ablation_per_tool
    from atla_ms.eval.report import read_results

    if o.metric not in ("best", "first", "final", "mean"):
        raise UserError(f"unknown --metric {o.metric!r}: choose best, first, final or mean")
    base, ablated = read_results([o.base]), read_results([o.ablation])
    return _emit(ablation_per_tool(base, ablated, o.method, o.metric), o.out)


@dataclass(frozen=True)
class Training:
    run_dirs: tyro.conf.Positional[tuple[Path, ...]] = ()
    """Trained run folders (none: read --csv)."""
    csv: Path = Path("training.csv")
    """Written from the runs, or read without them."""
    png: Path | None = None
    """The plot: one line per run, coloured by its name less -seedN."""


def training(o: Training) -> int:
    from atla_ms.eval.analyses import (
        TRAINING_FIELDS,
        plot_training_rows,
        read_training_csv,
        training_rows,
        write_rows_csv,
    )

    if o.run_dirs:
        rows = training_rows(list(o.run_dirs))
        write_rows_csv(o.csv, rows, TRAINING_FIELDS)
    elif o.csv.is_file():
        rows = read_training_csv(o.csv)
    else:
        raise UserError(f"no such CSV: {o.csv} (give run folders to write it)")
    if o.png:
        plot_training_rows(o.png, rows)
    print(f"{len(rows)} rows of {len({r['run'] for r in rows})} runs" + (f"; plot: {o.png}" if o.png else ""))
    return 0


@dataclass(frozen=True)
class TrainingPerTool:
    csv: Path
    """Written from the runs, or read without them."""
    run_dirs: tyro.conf.Positional[tuple[Path, ...]] = ()
    """Trained run folders whose saved replay is read (none: read --csv)."""
    last: int = 1000
    """Episodes at the end of each run's replay."""
    out: Path | None = None


def training_per_tool(o: TrainingPerTool) -> int:
    from atla_ms.eval.analyses import read_rows_csv, replay_rows, training_returns_per_tool, write_rows_csv

    if o.last < 1:
        raise UserError(f"--last must be 1 or more, not {o.last}")
    if not o.run_dirs:
        if not o.csv.is_file():
            raise UserError(f"no such CSV: {o.csv} (give run folders to write it)")
        return _emit(training_returns_per_tool(read_rows_csv(o.csv)), o.out)
    missing = [str(r) for r in o.run_dirs if not (r / "config.json").is_file()]
    if missing:
        raise UserError(f"not a trained run (no config.json): {', '.join(missing)}")
    per_run = {run_dir: replay_rows(run_dir, o.last) for run_dir in o.run_dirs}
    empty = [str(run_dir) for run_dir, rows in per_run.items() if not rows]
    if empty:
        raise UserError(
            f"no saved replay episodes in {', '.join(empty)} (a run trained without the meta buffer, "
            "or with save_buffers off, keeps none): leave them out"
        )
    rows = [row for rows in per_run.values() for row in rows]
    write_rows_csv(o.csv, rows)
    return _emit(training_returns_per_tool(rows), o.out)


@dataclass(frozen=True)
class InnerLoop:
    run_dirs: tyro.conf.Positional[tuple[Path, ...]]
    """Trained meta-learners (ATLA, AT, ...) whose saved replay is read."""
    out: Path | None = None


def inner_loop(o: InnerLoop) -> int:
    from atla_ms.eval.diagnostics import inner_loop
    from atla_ms.learners.run import Run

    if not o.run_dirs:
        raise UserError("give one or more trained run folders: atla-ms report inner-loop RUN_DIR [RUN_DIR ...]")
    return _emit(inner_loop([Run.open(d) for d in o.run_dirs]), o.out)


@dataclass(frozen=True)
class Calibration:
    run_dirs: tyro.conf.Positional[tuple[Path, ...]]
    """Trained runs."""
    episodes: int = 2
    """Exploration episodes per tool, one adaptation round on them (2: the first round of the
    2-episode protocol that findings section 3 measured; the paper's round is 20)."""
    training_tools: int = 9
    """How many of the run's training tools (every k-th) to hold against the test split."""
    out: Path | None = None


def calibration(o: Calibration) -> int:
    from atla_ms.eval.diagnostics import critic_calibration
    from atla_ms.learners.run import Run
    from atla_ms.tools import tool_names

    if not o.run_dirs:
        raise UserError("give one or more trained run folders: atla-ms report calibration RUN_DIR [RUN_DIR ...]")
    if o.episodes < 1 or o.training_tools < 1:
        raise UserError("--episodes and --training-tools must be 1 or more")
    runs = [Run.open(d) for d in o.run_dirs]
    train = list(runs[0].tools)
    step = max(1, len(train) // o.training_tools)
    groups = {"test": tool_names("test"), "training": train[::step][: o.training_tools]}
    return _emit(critic_calibration(runs, groups, o.episodes), o.out)


@dataclass(frozen=True)
class Budgets:
    results: tyro.conf.Positional[tuple[str, ...]]
    """BUDGET=RESULTS pairs, one per budget: ``quick=docs/results/push_quick_eval`` (a results.csv or its folder)."""
    task: TaskName
    """The task the results are on: its horizon turns a budget into training transitions."""
    out: Path
    """Folder for budgets.md (the tables) and budgets.png (the figure)."""
    title: str = ""


def _best_checkpoints(results: Path) -> dict[tuple[str, int], int]:
    """The best.pt transitions kept by the ledger beside a ``results.csv`` (given as the file or
    its folder); another CSV has no ledger of its own."""
    from atla_ms.eval.ledger import RESULTS, Ledger

    if results.is_dir() or results.name == RESULTS:
        return Ledger.read(results if results.is_dir() else results.parent).best_checkpoints()
    return {}


def budgets(o: Budgets) -> int:
    from atla_ms.atomic import write_text_atomic
    from atla_ms.eval.budget_sweep import budget_results, budget_tables, paper_reference, plot_budgets
    from atla_ms.eval.report import read_results

    pairs = [item.partition("=") for item in o.results]
    bad = [item for item, (budget, eq, path) in zip(o.results, pairs) if not (budget and eq and path)]
    if bad or not pairs:
        raise UserError(
            f"give BUDGET=RESULTS pairs (e.g. medium=docs/results/push_medium), not {' '.join(bad) or 'nothing'}"
        )
    names = [budget for budget, _, _ in pairs]
    if len(set(names)) < len(names):
        raise UserError(f"each budget once: {', '.join(names)}")
    points = [
        budget_results(o.task, budget, read_results([Path(path)]), _best_checkpoints(Path(path)))
        for budget, _, path in pairs
    ]
    paper = paper_reference(o.task, {c.tool for p in points for c in p.curves})
    table = (f"# {o.title}\n\n" if o.title else "") + budget_tables(points, paper)
    figure = plot_budgets(o.out / "budgets.png", points, o.title, paper)  # first: a failed plot leaves no table
    print(table, end="")
    print(f"wrote {write_text_atomic(o.out / 'budgets.md', table)}")
    print(f"wrote {figure}")
    return 0


COMMANDS = {
    "tables": Command(Tables, tables, "one report folder (tables, questions, curves) from results.csv files"),
    "compare": Command(Compare, compare, "the same runs adapted with two protocols, paired by (tool, seed)"),
    "ablation": Command(Ablation, ablation, "a method against itself with an ablation, per test tool"),
    "training": Command(Training, training, "training curves of several runs in one CSV and plot"),
    "inner-loop": Command(InnerLoop, inner_loop, "does meta-training's inner loop improve within a tool's visit?"),
    "calibration": Command(
        Calibration, calibration, "the critic's Q against the returns of a new tool's first episodes"
    ),
    "budgets": Command(
        Budgets, budgets, "each method's scores and the questions' P(X > Y) against the training budget"
    ),
    "training-per-tool": Command(
        TrainingPerTool, training_per_tool, "each method's return on each training tool, from its saved replay"
    ),
}
