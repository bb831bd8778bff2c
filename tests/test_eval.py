"""Evaluation: the adaptation protocol on a tiny run, reports, resumable experiments, the main
job end to end, videos, adapting to a user's mesh, and bad input."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from atla_ms.cli import main as cli
from atla_ms.errors import ConfigError, EvaluationError, UserError
from atla_ms.eval.evaluation import evaluate_run, with_description_edits
from atla_ms.eval.experiment import ExperimentConfig, experiment_protocol, run_experiment
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.eval.records import evaluate_runs, read_record, why_not_read
from atla_ms.eval.report import read_results, write_tables
from atla_ms.eval.results_file import read_results_csv
from atla_ms.learners.adaptation import EvaluationPlan
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.local_adaptation import sac_from_state
from atla_ms.learners.run import Run
from atla_ms.tools import tool_names

TOOLS = ("hammer", "wrench")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    """One trained run, the least an evaluation needs: SAC on one tool, the tiny budget."""
    out = tmp_path_factory.mktemp("small")
    exp = ExperimentConfig(
        methods=("sac",), seeds=1, budget="tiny", tools=("hammer",), test_tools=("crowbar",), rollout_workers=0
    )
    run_experiment(exp, out, progress=False)
    return out / "runs" / "sac-seed0"


def _two_by_two(out: Path, test_tools: tuple[str, ...] | None = None):
    """AT and SAC x 2 seeds at the tiny budget: the experiment, its folder and its paths."""
    exp = ExperimentConfig(
        methods=("at", "sac"), seeds=2, budget="tiny", tools=TOOLS, test_tools=test_tools, rollout_workers=0
    )
    return exp, out, run_experiment(exp, out, progress=False)


@pytest.fixture(scope="module")
def tiny_experiment(tmp_path_factory):
    return _two_by_two(tmp_path_factory.mktemp("experiment"))


@pytest.fixture(scope="module")
def one_tool_experiment(tmp_path_factory):
    """The tiny experiment adapted to one test tool: for the tests that copy it and run it again
    (a record names its run's path, so a copy's runs are adapted again)."""
    return _two_by_two(tmp_path_factory.mktemp("one-tool"), test_tools=("crowbar",))


@pytest.mark.slow
def test_protocol_gives_numbers_for_all_nine_test_tools(tiny_experiment):
    _, out, paths = tiny_experiment
    protocol = AdaptationProtocol(iterations=2, episodes_per_iteration=1, eval_episodes=1, eval_every=2)
    curves = evaluate_run(out / "runs" / "at-seed0", protocol, progress=False)
    assert sorted(c.tool for c in curves) == sorted(tool_names("test"))
    assert all(len(c.returns) == 2 and c.eval_updates == [0, 2] and c.best >= c.final for c in curves)
    for key in ("results", "curves", "training", "table", "report"):
        assert Path(paths[key]).stat().st_size > 0, key
    assert Path(paths["curves"]).stat().st_size > 20_000, "the curves PNG has content"
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(out / "runs" / "at-seed0" / "tb" / "eval"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"eval/mean_best", "eval/mean_final", "eval/crowbar/return", "explore/crowbar/return"} <= tags
    assert [e.step for e in events.Scalars("explore/crowbar/return")] == [1, 2], "one point per adaptation iteration"
    assert [e.step for e in events.Scalars("eval/crowbar/return")] == [0, 1, 2], "the experiment's points, by updates"


@pytest.mark.slow
def test_table_is_methods_by_test_tools(tiny_experiment):
    _, _, paths = tiny_experiment
    lines = Path(paths["table"]).read_text().strip().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert header[-1] == "mean" and sorted(header[1:-1]) == sorted(tool_names("test"))
    rows = {line.strip("|").split("|")[0].strip(): line for line in lines[2:]}
    assert set(rows) == {"at", "sac", *(f"paper: {m}" for m in ("atla", "at-tinyla", "at", "at-xl", "sac-la", "sac"))}
    for method in ("at", "sac"):
        cells = [c.strip().strip("*") for c in rows[method].strip("|").split("|")[1:]]
        assert len(cells) == 10 and all("±" in c for c in cells)
        assert all(math.isfinite(float(c.split("±")[0])) for c in cells)
    crowbar = header.index("crowbar")
    assert rows["paper: atla"].strip("|").split("|")[crowbar].strip() == "15.4 ± 0.6", "the paper's Table A3"
    report = Path(paths["report"]).read_text()
    assert "budget `tiny`" in report and "wall time" in report and "curves.png" in report


@pytest.mark.slow
def test_the_diagnostic_reports_read_a_meta_runs_visits_and_its_critics_error(tiny_experiment, tmp_path, capsys):
    """`report inner-loop` splits a meta-learner's saved replay into its tool visits (tiny: 2
    meta iterations, one visit each) and refuses a baseline, which has none; `report
    calibration` gives the critic's Q - return on each tool group's exploration episodes."""
    from atla_ms.tasks import TASKS

    _, out, _ = tiny_experiment
    at = out / "runs" / "at-seed0"
    assert cli(["report", "inner-loop", str(at), "--out", str(tmp_path / "inner.md")]) == 0
    rows = [r.strip("|").split("|") for r in (tmp_path / "inner.md").read_text().splitlines()[2:]]
    assert [c.strip() for c in rows[0][:2]] == ["at-seed0", "2"], rows
    assert rows[0][-1].strip().endswith("/2") and rows[-1][0].strip() == "**at, all runs**"
    capsys.readouterr()
    assert cli(["report", "inner-loop", str(out / "runs" / "sac-seed0")]) == 2
    assert "has no tool visits" in capsys.readouterr().err

    args = ["report", "calibration", str(at), "--episodes", "1", "--training-tools", "1"]
    assert cli([*args, "--out", str(tmp_path / "calibration.md")]) == 0
    rows = [r.strip("|").split("|") for r in (tmp_path / "calibration.md").read_text().splitlines()[2:]]
    horizon = TASKS["push"][1].horizon
    assert [(r[1].strip(), int(r[2])) for r in rows] == [("test (9)", 9 * horizon), ("training (1)", horizon)]
    assert all(math.isfinite(float(v)) for r in rows for v in r[3:]), rows


@pytest.mark.slow
def test_report_combines_results_and_refuses_a_result_given_twice(tiny_experiment, tmp_path, capsys):
    _, out, paths = tiny_experiment
    assert cli(["report", "tables", str(out), "--out", str(tmp_path / "combined"), "--task", "push"]) == 0
    assert "| at |" in capsys.readouterr().out
    assert (tmp_path / "combined" / "table.md").read_text() == Path(paths["table"]).read_text(), (
        "results.csv round-trips to the same table, the paper's rows included"
    )
    questions = (tmp_path / "combined" / "questions.md").read_text()
    assert questions == (out / "questions.md").read_text() and "| Q2 | at vs sac |" in questions
    assert "| Q2 | at vs sac | meta-learning, without language | +0.92 |" in questions, "the paper: 12.2 - 11.3"
    assert "**no clear direction in the paper (" in questions, "SAC's spread over the paper's seeds is wide on push"
    write_tables(tmp_path / "no-task", read_results([out / "results.csv"]))  # the CSV itself, as under docs/results/
    assert (
        "| Q2 | at vs sac | meta-learning, without language | - |"
        in (tmp_path / "no-task" / "questions.md").read_text()
    )
    assert "P(" not in (tmp_path / "combined" / "aggregates.md").read_text(), "no atla here: no improvement table"
    assert "mean [95% CI]" in (tmp_path / "combined" / "aggregates.md").read_text()
    assert (tmp_path / "combined" / "curves.png").stat().st_size > 20_000
    assert "## Zero-shot reward" in (tmp_path / "combined" / "report.md").read_text()
    curves = read_results_csv(Path(paths["results"]))
    first_rows = {
        line.strip("|").split("|")[0].strip(): line
        for line in (tmp_path / "combined" / "table_first.md").read_text().strip().splitlines()[2:]
    }
    for method in ("at", "sac"):
        per_seed = {}
        for c in curves:
            if c.method == method:
                per_seed.setdefault((c.train_seed, c.eval_seed), []).append(c.curve[0])
        expected = f"{np.mean([np.mean(v) for v in per_seed.values()]):.1f}"
        mean_cell = first_rows[method].strip("|").split("|")[-1].strip().strip("*")
        assert mean_cell.split(" ± ")[0] == expected, (
            "the zero-shot table holds each curve's first return, averaged over tools then seeds"
        )
    with pytest.raises(EvaluationError, match="give each result once"):
        read_results([out, out])
    with pytest.raises(EvaluationError, match="no results.csv"):
        read_results([tmp_path])
    with pytest.raises(EvaluationError, match="no such results file: .*missing.csv"):
        read_results([tmp_path / "missing.csv"])


def synthetic_results(path: Path, methods=("at", "sac"), seeds=2, rounds=2) -> Path:
    """A results.csv of made-up curves on the 9 test tools, written as an experiment writes one."""
    from atla_ms.eval.curves import Curve
    from atla_ms.eval.results_file import write_results_csv

    rng = np.random.default_rng(0)
    curves = [
        Curve(
            m, s, 0, t, list(rng.uniform(5, 10, rounds)), [0.0] * rounds, list(range(rounds + 1)),
            list(rng.uniform(5, 10, rounds + 1)), [0.0] * (rounds + 1),
        )
        for m in methods
        for s in range(seeds)
        for t in tool_names("test")
    ]  # fmt: skip
    return write_results_csv(path, curves)


def test_the_adaptation_table_pairs_final_and_start_by_tool_and_seed(tmp_path):
    from atla_ms.eval.tables import adaptation_table

    curves = read_results([synthetic_results(tmp_path / "results.csv", methods=("sac",))])
    gains = [c.final - c.first for c in curves]
    row = adaptation_table(curves).splitlines()[2]
    assert row.startswith(f"| sac | {np.mean(gains):+.2f} [")
    assert row.endswith(f"| {sum(g > 0 for g in gains)}/{len(gains)} |")
    low, high = (float(x) for x in re.search(r"\[([-+.\d]+), ([-+.\d]+)\]", row).groups())
    assert low <= np.mean(gains) <= high


def test_a_report_refuses_a_cut_or_foreign_results_file_and_incomplete_results(tmp_path, capsys):
    """A results.csv cut off mid-row, one without the columns, or results that lack a tool or
    an evaluation point are refused in one line that names the problem (or, with
    --allow-incomplete, reported with the gaps written at the top)."""
    whole = synthetic_results(tmp_path / "results.csv").read_bytes()
    cut = tmp_path / "cut.csv"
    cut.write_bytes(whole[:300])
    assert cli(["report", "tables", str(cut), "--out", str(tmp_path / "r")]) == 2
    assert "is cut off or damaged" in capsys.readouterr().err and not (tmp_path / "r").exists()
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("a,b\n1,2\n")
    assert cli(["report", "tables", str(foreign), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "lacks the column(s) eval_seed, iteration, method" in err and err.count("\n") == 1
    lines = whole.decode().splitlines()
    rows_per_curve = 3  # tiny: 2 rounds, then the evaluation after the last
    fewer = tmp_path / "fewer.csv"  # the last curve has lost its last evaluation point, the rest a tool
    fewer.write_text("\n".join(lines[: 1 + 9 * rows_per_curve] + lines[1 + 9 * rows_per_curve + 3 : -1]) + "\n")
    assert cli(["report", "tables", str(fewer), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "is incomplete (at, train seed 1, eval seed 0: no curve on crowbar" in err, err
    assert "of 3 evaluation points" in err and "--allow-incomplete" in err
    assert cli(["report", "tables", str(fewer), "--out", str(tmp_path / "r"), "--allow-incomplete"]) == 0
    assert (tmp_path / "r" / "report.md").read_text().splitlines()[2].startswith("**Incomplete:** ")


def test_a_results_file_of_the_old_layout_reads_with_its_labels_split():
    """Before the ablations column, ``method`` held the report row's label."""
    import io

    from atla_ms.eval.results_file import read_results_csv

    old = (
        "method,train_seed,eval_seed,tool,iteration,return,success,eval_return,eval_success\n"
        "atla (no-meta-buffer),0,0,crowbar,1,5.0,0.0,6.0,0.0\n"
        "atla (no-meta-buffer),0,0,crowbar,2,,,7.0,0.0\n"
        "sac,1,0,crowbar,1,4.0,0.0,3.0,0.0\n"
    )
    path = Path(__import__("tempfile").mkdtemp()) / "old.csv"
    path.write_text(io.StringIO(old).getvalue())
    ablated, plain = read_results_csv(path)
    assert (ablated.method, ablated.ablations, ablated.eval_returns) == ("atla", ("no-meta-buffer",), [6.0, 7.0])
    assert (plain.method, plain.ablations, plain.label) == ("sac", (), "sac")


def test_a_published_page_is_what_its_results_file_makes(tmp_path):
    """docs/results/ pages are made, not edited: remaking one from its CSV (as experiments.sh's
    ``pages`` step does) gives the committed tables and page word for word."""
    folder = Path(__file__).parents[1] / "docs/results/push_medium_atla_rerun"
    title = "Push at medium: ATLA trained again"
    assert title in (Path(__file__).parents[1] / "scripts/experiments.sh").read_text()
    if (folder / "notes.md").exists():  # the page opens with its folder's notes
        (tmp_path / "notes.md").write_text((folder / "notes.md").read_text())
    cli(["report", "tables", str(folder / "results.csv"), "--out", str(tmp_path), "--title", title,
         "--task", "push", "--allow-incomplete"])  # fmt: skip
    for name in ("table.md", "table_final.md", "table_first.md", "report.md"):
        assert (tmp_path / name).read_text() == (folder / name).read_text(), f"{folder.name}/{name} is stale"
    assert (tmp_path / "results.csv").read_text() == (folder / "results.csv").read_text()


@pytest.mark.slow
def test_restarted_experiment_skips_finished_runs_and_gives_the_same_report(tiny_experiment, capsys):
    exp, out, paths = tiny_experiment
    before = Path(paths["results"]).read_text()
    again = run_experiment(exp, out, progress=False)
    printed = capsys.readouterr().out
    assert printed.count("trained already, skipping") == 4 and printed.count("evaluated already, skipping") == 4
    assert Path(again["results"]).read_text() == before


@pytest.mark.slow
def test_an_experiment_stopped_between_runs_leaves_the_finished_runs_results(
    one_tool_experiment, tmp_path, monkeypatch
):
    """One run after another, results.csv is rewritten after each, as the Tune path streams it:
    a session that ends mid-experiment keeps the rows of the runs it finished."""
    import shutil

    from atla_ms.eval.trial import Trial

    exp, out, _ = one_tool_experiment
    copy = tmp_path / "exp"
    shutil.copytree(out, copy)
    (copy / "results.csv").unlink()
    run, calls = Trial.run, []

    def stopped_at_the_second(trial, *args, **kwargs):
        calls.append(trial.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return run(trial, *args, **kwargs)

    monkeypatch.setattr(Trial, "run", stopped_at_the_second)
    with pytest.raises(KeyboardInterrupt):
        run_experiment(exp, copy, progress=False)
    written = read_results_csv(copy / "results.csv")
    assert {(c.method, c.train_seed) for c in written} == {("at", 0)}, "the first run's rows, and only those"


@pytest.mark.slow
def test_a_run_whose_folder_is_gone_is_carried_from_the_ledger_not_trained_again(one_tool_experiment, tmp_path, capsys):
    """A later session that has only results.csv and experiment.json (a published page's)
    keeps their runs' results and report; a run whose entry does not match exactly (another
    protocol, another config, rows missing from the CSV) is not carried."""
    import shutil

    from atla_ms.eval.experiment import experiment_trials
    from atla_ms.eval.ledger import Ledger

    exp, out, paths = one_tool_experiment
    copy = tmp_path / "exp"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "runs" / "at-seed0")
    capsys.readouterr()
    again = run_experiment(exp, copy, progress=False)
    printed = capsys.readouterr().out
    assert printed.count("carried from experiment.json") == 1 and "at-seed0: carried" in printed
    assert not (copy / "runs" / "at-seed0").exists(), "not trained again"
    assert Path(again["results"]).read_text() == Path(paths["results"]).read_text()
    assert "at-seed0: " in Path(again["report"]).read_text(), "its parameter count stays on the report"

    ledger = Ledger.read(copy)
    trial = next(t for t in experiment_trials(exp, copy) if t.name == "at-seed0")
    assert ledger.carried(trial) is not None
    other_protocol = replace(trial, protocol=replace(trial.protocol, eval_episodes=trial.protocol.eval_episodes + 1))
    other_config = replace(trial, config=replace(trial.config, sac=replace(trial.config.sac, lr=1e-4)))
    assert ledger.carried(other_protocol) is None and ledger.carried(other_config) is None
    ledger.curves.remove(next(c for c in ledger.curves if (c.method, c.train_seed) == ("at", 0)))
    assert ledger.carried(trial) is None, "a curve missing from the CSV"
    (copy / "experiment.json").write_text("{not json")
    with pytest.raises(EvaluationError, match="experiment.json is damaged"):
        Ledger.read(copy)


@pytest.mark.slow
def test_a_sitting_trains_at_most_max_new_runs_and_reports_what_is_done(one_tool_experiment, tmp_path, capsys):
    import shutil

    exp, out, _ = one_tool_experiment
    copy = tmp_path / "exp"
    shutil.copytree(out, copy)
    for name in ("sac-seed0", "sac-seed1"):
        shutil.rmtree(copy / "runs" / name)
    (copy / "experiment.json").unlink()  # nothing to carry: both must be trained again
    capsys.readouterr()
    # A record names its run's path, so the copy's AT runs are evaluated again: 2 of the 3 new runs.
    paths = run_experiment(replace(exp, max_new_runs=3), copy, progress=False)
    assert "1 run(s) left for a later sitting: sac-seed1" in capsys.readouterr().out
    assert (copy / "runs" / "sac-seed0").is_dir() and not (copy / "runs" / "sac-seed1").exists()
    done = {(c.method, c.train_seed) for c in read_results_csv(paths["results"])}
    assert done == {("at", 0), ("at", 1), ("sac", 0)}
    assert "runs done: 3 of 4" in Path(paths["report"]).read_text()
    with pytest.raises(UserError, match="nothing to report"):
        run_experiment(replace(exp, max_new_runs=0), tmp_path / "empty", progress=False)
    with pytest.raises(ConfigError, match="max new runs must be 0"):
        replace(exp, max_new_runs=-1)


@pytest.mark.slow
def test_evaluating_with_another_protocol_leaves_the_experiments_record_as_it_was(tiny_experiment, tmp_path):
    """`atla-ms evaluate` keeps its curves beside its report: the runs' eval.json (which the
    experiment reads back) and timing stay, and runs of the same name get a folder each."""
    _, out, _ = tiny_experiment
    runs = [out / "runs" / "sac-seed0", out / "runs" / "sac-seed1"]
    kept = [r / name for r in runs for name in ("eval.json", "timing.json")]
    before = [p.read_bytes() for p in kept]
    variant = AdaptationProtocol(
        iterations=2,
        episodes_per_iteration=1,
        tools=("crowbar",),
        eval_episodes=1,
        options=AdaptationOptions(warmup_transitions=10**6),
    )
    evaluate_runs([*runs, runs[0]], variant, tmp_path / "variant", rollout_workers=0, progress=False)
    assert [p.read_bytes() for p in kept] == before
    both = evaluate_runs([out / "runs" / "at-seed0", runs[0]], variant, tmp_path / "both", 0, progress=False)
    questions = Path(write_tables(tmp_path / "both", both, task="push")["questions"]).read_text()
    assert "| Q2 | at vs sac | meta-learning, without language | -5.10 |" in questions, "the paper on the crowbar"
    records = tmp_path / "variant" / "runs"
    assert sorted(p.name for p in records.iterdir()) == ["0-sac-seed0", "2-sac-seed0", "sac-seed1"]
    (curve,) = read_record(records / "sac-seed1", runs[1], variant)
    assert curve.tool == "crowbar" and (records / "sac-seed1" / "tb" / "eval").is_dir()
    shorter = replace(variant, iterations=1)
    assert read_record(records / "sac-seed1", runs[1], shorter) is None, "another protocol"
    assert why_not_read(records / "sac-seed1", runs[1], shorter) == "eval.json holds another protocol"
    assert why_not_read(records / "sac-seed1", runs[1], variant) == ""
    assert why_not_read(records / "sac-seed1", records / "sac-seed1", variant) == "the run has no best.pt"
    with pytest.raises(EvaluationError, match="would record over the evaluation of .*sac-seed0 itself"):
        evaluate_runs([runs[0]], variant, out, rollout_workers=0, progress=False)  # out/runs/sac-seed0 is the run
    assert [p.read_bytes() for p in kept] == before
    (tmp_path / "a-file").write_text("")
    with pytest.raises(EvaluationError, match="--out .*a-file is a file: give a folder"):
        evaluate_runs([runs[0]], variant, tmp_path / "a-file", rollout_workers=0, progress=False)


@pytest.mark.slow
def test_evaluate_reads_back_what_it_adapted_until_the_checkpoint_changes(tiny_experiment, tmp_path, capsys):
    """An interrupted `atla-ms evaluate` picks up where it was: a run adapted into the same
    --out with the same protocol from the same best.pt is read back, not adapted anew."""
    _, out, _ = tiny_experiment
    runs = [out / "runs" / "sac-seed0", out / "runs" / "sac-seed1"]
    variant = AdaptationProtocol(iterations=1, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=1)
    first = evaluate_runs(runs, variant, tmp_path / "v", rollout_workers=0, progress=False)
    capsys.readouterr()

    again = evaluate_runs(runs, variant, tmp_path / "v", rollout_workers=0, progress=False)
    assert capsys.readouterr().out.count("adapted with this protocol already") == 2
    assert again == first
    # rounds of None episodes (older records' default) are the run's own: 1 at the tiny budget
    record = tmp_path / "v" / "runs" / "sac-seed0"
    assert read_record(record, runs[0], replace(variant, episodes_per_iteration=None)) is not None
    assert (
        why_not_read(record, runs[0], replace(variant, episodes_per_iteration=2)) == "eval.json holds another protocol"
    )

    best = runs[1] / "checkpoints" / "best.pt"
    stat = best.stat()
    os.utime(best, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # as if retrained
    stale = why_not_read(tmp_path / "v" / "runs" / "sac-seed1", runs[1], variant)
    assert stale == "eval.json was adapted from another checkpoint or descriptions (mtime_ns differ)"
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    record = json.loads((tmp_path / "v" / "runs" / "sac-seed1" / "eval.json").read_text())
    (damaged / "eval.json").write_text(json.dumps({**record, "adapted_from": "not a source"}))
    assert read_record(damaged, runs[1], variant) is None
    assert "(best_pt, size, mtime_ns, corpus, edits differ)" in why_not_read(damaged, runs[1], variant)
    longer = AdaptationProtocol(iterations=2, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=1)
    evaluate_runs(runs, variant, tmp_path / "v", rollout_workers=0, progress=False)
    evaluate_runs(runs[:1], longer, tmp_path / "v", rollout_workers=0, progress=False)
    evaluate_runs(runs[:1], longer, tmp_path / "v", rollout_workers=0, progress=False, again=True)
    printed = capsys.readouterr().out
    assert printed.count("adapted with this protocol already") == 1, "only sac-seed0 with the first protocol"
    assert printed.count(": adapting") == 3
    assert ": adapting (eval.json holds another protocol)" in printed and ": adapting (--again)" in printed


@pytest.mark.slow
def test_a_description_ablation_adapts_the_trained_run_with_the_edited_text(tiny_experiment, tmp_path):
    """`atla-ms evaluate --description-ablation`: the same weights adapted with the crowbar's
    single sentence, labelled as the ablation (so reports pair it with the method's rows);
    `--descriptions 1`: every episode reads the tool's first description alone, and the trained
    tools' rows are untouched; a method without language is refused in one line."""
    exp = ExperimentConfig(
        methods=("sac-la",), seeds=1, budget="tiny", tools=TOOLS, test_tools=("crowbar",), rollout_workers=0
    )
    run_experiment(exp, tmp_path / "exp", progress=False)
    run = tmp_path / "exp" / "runs" / "sac-la-seed0"
    edited = AdaptationProtocol(
        iterations=1, episodes_per_iteration=1, eval_episodes=2, description_ablation="crowbar-single-sentence"
    )
    assert edited.tools == ("crowbar",), "by default, the edited tool"
    plain = AdaptationProtocol(iterations=1, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=2)
    (curve,) = evaluate_runs([run], edited, tmp_path / "edited", rollout_workers=0, progress=False)
    assert curve.label == "sac-la (crowbar-single-sentence)" and curve.tool == "crowbar"
    (same,) = evaluate_runs([run], plain, tmp_path / "plain", 0, progress=False)
    assert same.label == "sac-la" and same.eval_returns != curve.eval_returns, "the text reaches the policy"
    one = replace(plain, descriptions=1)
    (cut_curve,) = evaluate_runs([run], one, tmp_path / "one", 0, progress=False)
    assert cut_curve.label == "sac-la"
    record = json.loads((tmp_path / "one" / "runs" / "sac-la-seed0" / "eval.json").read_text())
    assert record["protocol"]["descriptions"] == 1
    full, cut = Run.open(run), with_description_edits(Run.open(run), one)
    assert len(cut.table.rows("crowbar")) == 1 < len(full.table.rows("crowbar"))
    np.testing.assert_array_equal(
        cut.table.vectors[cut.table.rows("crowbar")], full.table.vectors[full.table.rows("crowbar")[:1]]
    )
    ablated = with_description_edits(Run.open(run), edited)
    for tool in TOOLS:  # the rows the run trained with stay where its replay points, vectors and all
        for changed in (cut, ablated):
            np.testing.assert_array_equal(changed.table.rows(tool), full.table.rows(tool))
            np.testing.assert_array_equal(changed.table.vectors[: len(full.table.ids)], full.table.vectors)
    assert len(ablated.table.rows("crowbar")) == 1 and ablated.table.rows("crowbar")[0] >= len(full.table.ids)
    sac = sac_from_state(cut, cut.trained_sac_state())
    env = cut.collection_env(["crowbar"])
    try:
        episodes = cut.collector(env, sac).collect("crowbar", 3, seed=0)
    finally:
        env.close()
    assert {int(row) for e in episodes for row in e.language} == {int(cut.table.rows("crowbar")[0])}
    _, out, _ = tiny_experiment
    with pytest.raises(EvaluationError, match="at reads no descriptions"):
        evaluate_run(out / "runs" / "at-seed0", edited, progress=False)
    with pytest.raises(EvaluationError, match="at reads no descriptions, so --descriptions changes nothing"):
        evaluate_run(out / "runs" / "at-seed0", replace(plain, descriptions=1), progress=False)
    with pytest.raises(ConfigError, match="descriptions must be 1 or more"):
        AdaptationProtocol(descriptions=0)
    with pytest.raises(ConfigError, match=r"edits crowbar alone: adapt only that tool \(--tools crowbar\)"):
        AdaptationProtocol(tools=("crowbar", "faucet"), description_ablation="crowbar-single-sentence")


def test_an_ablated_run_keeps_its_label_wherever_it_is_evaluated(tmp_path):
    """A run trained with an ablation, evaluated by `atla-ms evaluate` beside its plain method,
    must not be pooled with it: its curves carry the ablation its config records, and an edit
    applied while adapting is added to it."""
    from atla_ms.learners.ablations import ABLATIONS, trained_ablations
    from atla_ms.learners.config import TrainConfig
    from atla_ms.learners.reptile import ReptileConfig

    assert trained_ablations(TrainConfig()) == ()
    assert trained_ablations(TrainConfig(language="random-matched")) == ("random-language-matched",)
    edits = ABLATIONS["trowel-no-handle"].corpus_edits
    edited = TrainConfig(corpus_edits=edits, reptile=ReptileConfig(use_meta_buffer=False))
    assert trained_ablations(TrainConfig.from_dict(edited.to_dict())) == ("no-meta-buffer", "trowel-no-handle")
    # an ablation of what a method does not use is refused, naming the methods to drop
    with pytest.raises(
        ConfigError, match="ablation no-meta-buffer changes meta-learning, which these methods do not use: sac-la, sac;"
    ):
        ExperimentConfig(methods=("atla", "sac-la", "sac"), ablation="no-meta-buffer")
    with pytest.raises(
        ConfigError, match="ablation random-language changes language, which these methods do not use: at;"
    ):
        ExperimentConfig(methods=("atla", "at"), ablation="random-language")

    exp = ExperimentConfig(
        methods=("atla",), seeds=1, budget="tiny", tools=TOOLS, test_tools=("crowbar",), rollout_workers=0
    )
    paths = run_experiment(replace(exp, ablation="no-meta-buffer"), tmp_path / "exp", progress=False)
    written = read_results_csv(Path(paths["results"]))
    assert {(c.method, c.ablations) for c in written} == {("atla", ("no-meta-buffer",))}, "apart, in the CSV too"
    run = tmp_path / "exp" / "runs" / "atla-no-meta-buffer-seed0"
    plain = AdaptationProtocol(iterations=1, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=1)
    (curve,) = evaluate_runs([run], plain, tmp_path / "a", 0, progress=False)
    assert curve.label == "atla (no-meta-buffer)"
    both = replace(plain, description_ablation="crowbar-single-sentence")
    (curve,) = evaluate_runs([run], both, tmp_path / "b", 0, progress=False)
    assert curve.ablations == ("no-meta-buffer", "crowbar-single-sentence")
    record = tmp_path / "a" / "runs" / run.name / "eval.json"  # as written before curves carried ablations
    data = json.loads(record.read_text())
    data["curves"][0]["method"] = "atla"
    del data["curves"][0]["ablations"]
    record.write_text(json.dumps(data))
    (curve,) = evaluate_runs([run], plain, tmp_path / "a", 0, progress=False)
    assert curve.label == "atla (no-meta-buffer)", "read back, relabelled"


def test_interrupted_experiment_resumes_the_unfinished_run(tmp_path):
    exp = ExperimentConfig(
        methods=("sac",), seeds=1, budget="tiny", tools=TOOLS, test_tools=("crowbar",), rollout_workers=0
    )
    run_experiment(exp, tmp_path, progress=False)
    run_dir = tmp_path / "runs" / "sac-seed0"
    metrics = run_dir / "metrics.csv"
    lines = metrics.read_text().splitlines()
    (run_dir / "eval.json").unlink()
    # Pretend the run stopped after its first iteration: roll its checkpoint and log back.
    from atla_ms.learners.checkpoint import load_checkpoint, save_checkpoint

    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    state["counters"]["iteration"] = 1
    save_checkpoint(run_dir / "checkpoints" / "last.pt", {k: v for k, v in state.items() if k != "format"})
    metrics.write_text("\n".join(lines[:2]) + "\n")
    run_experiment(exp, tmp_path, progress=False)
    assert [line.split(",")[0] for line in metrics.read_text().strip().splitlines()[1:]] == ["1", "2"]
    assert (run_dir / "eval.json").is_file()


def test_the_main_job_adapts_in_the_papers_rounds_but_at_the_test_budget():
    from atla_ms.eval.experiment import quickstart_config

    assert experiment_protocol(quickstart_config()).episodes_per_iteration == 20
    assert experiment_protocol(quickstart_config("tiny")).episodes_per_iteration == 1
    assert experiment_protocol(quickstart_config("quick", episodes=2)).episodes_per_iteration == 2
    with pytest.raises(ConfigError, match="--episodes must be 1 or more per adaptation round, not 0"):
        quickstart_config(episodes=0)


@pytest.mark.slow
def test_main_job_runs_end_to_end_with_a_test_budget(tmp_path):
    env = dict(os.environ)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "atla_ms.cli",
            "quickstart",
            "--budget",
            "tiny",
            "--run-dir",
            str(tmp_path / "qs"),
            "--tools",
            ",".join(TOOLS),
            "--test-tools",
            "crowbar,trowel",
            "--rollout-workers",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    assert "| atla | " in result.stdout and "curves: " in result.stdout
    assert (tmp_path / "qs" / "curves.png").is_file() and (tmp_path / "qs" / "report.md").is_file()


def test_video_before_and_after_adaptation(small_run, tmp_path):
    from atla_ms.eval.video import video

    before, _ = video(small_run, "crowbar", tmp_path / "before.mp4")
    after, _ = video(small_run, "crowbar", tmp_path / "after.mp4", adapted=True, iterations=1, episodes=2)
    assert before.stat().st_size > 10_000 and after.stat().st_size > 10_000


def test_adapt_to_a_users_own_mesh(small_run, tmp_path, monkeypatch, capsys):
    from atla_ms.eval.user_tool import adapt_user_tool

    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(tmp_path / "tools"))
    monkeypatch.setenv("ATLA_MS_CORPUS_DIR", str(tmp_path / "corpus"))
    mesh = tmp_path / "paddle.stl"
    blade = trimesh.creation.box(extents=[0.08, 0.06, 0.01])
    blade.apply_translation([0.1, 0, 0])
    handle = trimesh.creation.box(extents=[0.14, 0.02, 0.02])
    trimesh.boolean.union([blade, handle], engine="manifold").export(mesh)
    result = adapt_user_tool(
        small_run,
        mesh,
        ["A paddle has a flat blade on a short handle.", "It is used to push things."],
        iterations=2,
        episodes=2,
        plan=EvaluationPlan(episodes=3, every=1),
    )
    assert result.tool == "paddle" and len(result.curve.returns) == 2
    shown = capsys.readouterr().err
    assert "adapting to paddle: 100%" in shown and "2/2 [" in shown, "a bar over the rounds"
    # Before and after are means of K deterministic episodes on common starts, not one episode.
    assert len(result.before_returns) == len(result.after_returns) == 3 and result.curve.eval_updates == [0, 1, 2]
    assert result.before_return.estimate == pytest.approx(result.curve.eval_returns[0])
    assert result.after_return.estimate == pytest.approx(result.curve.eval_returns[-1])
    assert result.change.low <= result.change.estimate <= result.change.high
    for path in (result.checkpoint, result.plot, result.before, result.after):
        assert path.stat().st_size > 0
    # Never worse for a user: the weights kept are the better on starts apart from the reported ones.
    trained, adapted = (np.mean(x) for x in result.selection_returns)
    assert result.kept == ("adapted" if adapted > trained else "trained")
    from atla_ms.learners.adaptation import EvaluationPlan as Plan
    from atla_ms.learners.checkpoint import load_checkpoint

    assert Plan(3, 1, eval_set=1).starts("paddle") != Plan(3, 1).starts("paddle"), "selection starts are apart"
    saved = load_checkpoint(result.checkpoint)
    assert saved["kept"] == result.kept
    kept_state = saved["sac"]
    trained_state = load_checkpoint(small_run / "checkpoints" / "best.pt")["learner"]["sac"]
    same = all(torch.equal(kept_state["policy"][k], trained_state["policy"][k]) for k in trained_state["policy"])
    assert same == (result.kept == "trained"), "the checkpoint holds the weights it says it kept"


def test_options_that_read_a_replay_the_run_did_not_save_are_refused_before_any_work(small_run, tmp_path, monkeypatch):
    import shutil

    from atla_ms.eval.user_tool import adapt_user_tool

    run_dir = tmp_path / "run"
    shutil.copytree(small_run, run_dir)
    shutil.rmtree(run_dir / "checkpoints" / "buffer")
    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(tmp_path / "tools"))
    prior = replace(AdaptationOptions(), prior_fraction=0.5)
    protocol = AdaptationProtocol(iterations=1, episodes_per_iteration=1, eval_episodes=0, options=prior)
    with pytest.raises(EvaluationError, match=r"saved no training replay.*\(prior_fraction\): drop them"):
        evaluate_run(run_dir, protocol, progress=False)
    mesh = tmp_path / "bar.stl"
    trimesh.creation.box(extents=[0.2, 0.02, 0.02]).export(mesh)
    with pytest.raises(EvaluationError, match="saved no training replay"):
        adapt_user_tool(run_dir, mesh, ["A bar."], iterations=1, options=prior)
    assert not (tmp_path / "tools").exists() or not any((tmp_path / "tools").iterdir()), "nothing imported"


def test_bad_input_gives_one_clear_error(tmp_path, capsys):
    """Each is caught before any run is read or any work done, so no trained run is needed."""
    out = tmp_path / "experiment"  # none of its runs exists

    def error(*args) -> str:
        """The one line a bad command prints (its exit status checked)."""
        assert cli(list(args)) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: "), err
        return err[0]

    assert "does not exist" in error("evaluate", str(tmp_path / "nope"))
    (tmp_path / "empty").mkdir()
    assert "no config.json" in error("evaluate", str(tmp_path / "empty"))
    assert "unknown method 'magic'" in error("experiment", "--methods", "atla,magic", "--budget", "tiny")
    assert "unknown tool 'lightsaber'" in error("evaluate", str(out / "runs" / "at-seed0"), "--tools", "lightsaber")
    assert "eval seeds must be 1 or more" in error(
        "experiment", "--methods", "at", "--budget", "tiny", "--eval-seeds", "0", "--out", str(tmp_path / "y")
    )
    assert not (tmp_path / "y").exists()
    assert "rollout workers must be 0" in error("evaluate", str(out / "runs" / "at-seed0"), "--rollout-workers", "-1")
    (tmp_path / "out.txt").write_text("")
    assert "is a file: give a folder" in error(
        "evaluate", str(out / "runs" / "at-seed0"), "--out", str(tmp_path / "out.txt")
    )
    few = error("adapt", str(out / "runs" / "at-seed0"), "--mesh", str(tmp_path / "m.stl"), "--eval-episodes", "1")
    assert "give --eval-episodes 2 or more" in few
    none = error("adapt", str(out / "runs" / "at-seed0"), "--mesh", str(tmp_path / "m.stl"), "--episodes", "0")
    assert "--episodes must be 1 or more per adaptation round, not 0" in none
    assert "--iterations must be 1 or more adaptation rounds, not 0" in error(
        "video", str(out / "runs" / "at-seed0"), "--tool", "crowbar", "--adapted", "--iterations", "0"
    )
    with pytest.raises(SystemExit) as parsed:  # checked while the options are parsed: tyro's message, exit 2
        cli(["evaluate", str(tmp_path), "default", "--prior-fraction", "2"])
    assert parsed.value.code == 2 and "prior_fraction is a share of each batch" in capsys.readouterr().err
    assert "unknown command 'evaluat'" in error("evaluat", str(tmp_path))
    with pytest.raises(EvaluationError):
        evaluate_run(tmp_path / "empty", AdaptationProtocol())


@pytest.mark.slow
def test_evaluation_reads_only_the_config_and_the_best_checkpoint(tmp_path, tiny_experiment):
    """last.pt and the replay buffer are junk here: evaluating must not touch them."""
    import shutil

    _, out, _ = tiny_experiment
    run_dir = tmp_path / "run"
    shutil.copytree(out / "runs" / "at-seed0", run_dir)
    (run_dir / "checkpoints" / "last.pt").write_bytes(b"junk")
    (run_dir / "checkpoints" / "buffer.npz").write_bytes(b"junk")  # the first cut's replay
    segments = [p for p in (run_dir / "checkpoints" / "buffer").rglob("*") if p.is_file()]
    assert segments, "the run saved its replay (buffer/), so junking it tests something"
    for segment in segments:
        segment.write_bytes(b"junk")
    protocol = AdaptationProtocol(iterations=1, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=2)
    (curve,) = evaluate_run(run_dir, protocol, progress=False)
    assert curve.tool == "crowbar" and len(curve.returns) == 1


@pytest.mark.slow
def test_the_last_checkpoint_adapts_when_the_protocol_picks_it(tmp_path, tiny_experiment, capsys):
    """--checkpoint last adapts last.pt (best.pt is junk here), records which checkpoint it
    read, and is never read back as the best checkpoint's evaluation, nor that as its."""
    import shutil

    _, out, _ = tiny_experiment
    run_dir = tmp_path / "run"
    shutil.copytree(out / "runs" / "at-seed0", run_dir)
    best = run_dir / "checkpoints" / "best.pt"
    best_bytes = best.read_bytes()
    best.write_bytes(b"junk")
    last = AdaptationProtocol(
        iterations=1, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=2, checkpoint="last"
    )
    (curve,) = evaluate_runs([run_dir], last, tmp_path / "v", rollout_workers=0, progress=False)
    record = json.loads((tmp_path / "v" / "runs" / "run" / "eval.json").read_text())
    assert record["protocol"]["checkpoint"] == "last"
    assert record["adapted_from"]["last_pt"] == str((run_dir / "checkpoints" / "last.pt").resolve())

    best.write_bytes(best_bytes)
    evaluate_runs([run_dir], replace(last, checkpoint="best"), tmp_path / "v", rollout_workers=0, progress=False)
    evaluate_runs([run_dir], last, tmp_path / "v", rollout_workers=0, progress=False)
    printed = capsys.readouterr().out
    assert printed.count(": adapting") == 3, "neither checkpoint's record stands for the other's"

    (run_dir / "checkpoints" / "last.pt").unlink()
    with pytest.raises(EvaluationError, match="no checkpoints/last.pt"):
        evaluate_run(run_dir, last, progress=False)


@pytest.mark.slow
def test_a_damaged_run_directory_gives_one_clear_error(tmp_path, tiny_experiment, capsys):
    import shutil

    _, out, _ = tiny_experiment
    run_dir = tmp_path / "run"
    shutil.copytree(out / "runs" / "at-seed0", run_dir)
    (run_dir / "config.json").write_text('{"task": "push", "method": ')
    assert cli(["evaluate", str(run_dir), "--rollout-workers", "0"]) == 2
    assert "config.json is damaged" in capsys.readouterr().err
    (run_dir / "config.json").write_text('{"task": "push", "method": "magic"}')
    with pytest.raises(EvaluationError, match="not a valid run config: unknown method 'magic'"):
        evaluate_run(run_dir, AdaptationProtocol(iterations=1, tools=("crowbar",)), progress=False)


@pytest.mark.slow
def test_evaluation_episodes_are_apart_from_adaptation_and_shared_by_every_method(tiny_experiment):
    """Deterministic evaluation at updates 0, 1, 2 (tiny budget: K = 2, every update), from
    starts that depend on the tool alone; the exploration transitions are all that is learned."""
    from atla_ms.learners.adaptation import EvaluationPlan

    _, out, paths = tiny_experiment
    curves = read_results_csv(Path(paths["results"]))
    assert all(c.eval_updates == [0, 1, 2] and len(c.returns) == 2 for c in curves)
    plan = EvaluationPlan(episodes=2, every=1)
    assert plan.starts("crowbar") == EvaluationPlan(episodes=2, every=5).starts("crowbar"), "the schedule is apart"
    assert plan.starts("crowbar") != plan.starts("trowel") != EvaluationPlan(2, 1, eval_set=1).starts("trowel")
    assert EvaluationPlan(episodes=4, every=3).points(10) == [0, 3, 6, 9, 10]
    protocol = AdaptationProtocol(iterations=2, episodes_per_iteration=1, tools=("crowbar",), eval_episodes=2)
    (curve,) = evaluate_run(out / "runs" / "sac-seed0", protocol, progress=False)
    (again,) = evaluate_run(out / "runs" / "sac-seed0", protocol, progress=False)
    assert curve.eval_returns == again.eval_returns, "deterministic episodes from fixed starts"
    assert curve.first == curve.eval_returns[0] and curve.explore_best == max(curve.returns)


def test_budgets_from_medium_up_adapt_with_the_papers_rounds():
    assert experiment_protocol(ExperimentConfig(budget="medium")).episodes_per_iteration == 20
    assert experiment_protocol(ExperimentConfig(budget="large")).episodes_per_iteration == 20
    assert experiment_protocol(ExperimentConfig(budget="quick")).episodes_per_iteration == 2
    assert experiment_protocol(ExperimentConfig(budget="medium", adapt_episodes=2)).episodes_per_iteration == 2
    with pytest.raises(ConfigError, match="adapt episodes must be 1 or more"):
        ExperimentConfig(adapt_episodes=0)


def test_budgets_from_medium_up_differ_in_data_alone():
    """medium, large and paper: the same adaptation and evaluation; large is 1/10 of the paper's
    transitions on medium's split, about 3x medium's data."""
    from atla_ms.eval.budgets import BUDGETS

    def episodes(budget):
        return BUDGETS[budget].training_episodes

    assert episodes("large") * 10 == episodes("paper") == 100_000 and episodes("medium") == 3_350
    assert replace(BUDGETS["large"], iterations=BUDGETS["medium"].iterations) == BUDGETS["medium"]


def test_the_budget_report_places_each_budget_at_its_transitions_and_compares_at_each(tmp_path, capsys):
    from atla_ms.eval.curves import scores
    from atla_ms.eval.statistics import mean_interval, probability_of_improvement
    from atla_ms.eval.tables import paper_table

    quick = synthetic_results(tmp_path / "quick.csv", methods=("atla", "at"))
    medium = synthetic_results(tmp_path / "medium.csv", methods=("atla", "at", "sac"), rounds=3)
    out = tmp_path / "report"
    assert cli(["report", "budgets", "--task", "push", f"quick={quick}", f"medium={medium}", "--out", str(out)]) == 0
    table = (out / "budgets.md").read_text()
    assert (out / "budgets.png").stat().st_size > 0
    curves = read_results([medium])
    zero_shot = mean_interval(scores(curves, "atla", "first"))
    # medium: 67 meta iterations x 5 base iterations x 10 episodes x push's 25 steps
    assert f"| atla | medium | 83,750 | 2 x 9 | {zero_shot} |" in table
    assert "| atla | quick | 7,500 | 2 x 9 |" in table
    paper_atla = np.mean([paper_table("push")["atla"][t][0] for t in tool_names("test")])
    assert f"| atla | the paper's Table A3 | 2,500,000 | 3 seeds | - | - | {paper_atla:.2f} | - |" in table
    p_medium = probability_of_improvement(scores(curves, "atla", "best"), scores(curves, "at", "best"))
    assert re.search(rf"\| P\(atla > at\) \| [^|]+ \| [^|]+ \| {re.escape(str(p_medium))} \|", table)
    assert re.search(r"\| P\(at > sac\) \| [^|]+ \| - \| ", table)  # quick has no sac: no cell
    capsys.readouterr()
    assert cli(["report", "budgets", "--task", "push", f"quick={quick}", "medium", "--out", str(out)]) == 2
    assert "give BUDGET=RESULTS pairs" in capsys.readouterr().err
    assert cli(["report", "budgets", "--task", "push", f"huge={quick}", "--out", str(out)]) == 2
    assert "unknown budget 'huge'" in capsys.readouterr().err


@pytest.mark.slow
def test_the_calibration_report_compares_q_with_the_returns_on_test_and_training_tools(tiny_experiment, tmp_path):
    _, out, _ = tiny_experiment
    report = tmp_path / "calibration.md"
    run = out / "runs" / "sac-seed0"
    assert (
        cli(["report", "calibration", str(run), "--episodes", "1", "--training-tools", "1", "--out", str(report)]) == 0
    )
    rows = [line.split("|")[1:-1] for line in report.read_text().splitlines() if line.startswith("| sac-seed0")]
    assert [(r[1].strip(), int(r[2])) for r in rows] == [("test (9)", 9 * 25), ("training (1)", 25)], (
        "one episode a tool"
    )
    for r in rows:
        bias, bias_after, error, error_after = (float(x) for x in r[3:7])
        assert error >= abs(bias) and error_after >= abs(bias_after), "a mean absolute error bounds the mean error"


@pytest.mark.slow
def test_the_budget_report_says_where_in_training_each_runs_checkpoint_was_taken(tiny_experiment, tmp_path):
    """The ledger's training curves give the transitions at each run's best.pt: the same the
    checkpoint itself counted when it was written."""
    from atla_ms.learners.checkpoint import load_checkpoint

    _, out, _ = tiny_experiment
    report = tmp_path / "budgets"
    assert cli(["report", "budgets", "--task", "push", f"tiny={out}", "--out", str(report)]) == 0
    table = (report / "budgets.md").read_text()
    for method in ("at", "sac"):
        at = [
            load_checkpoint(out / "runs" / f"{method}-seed{s}" / "checkpoints" / "best.pt")["counters"] for s in (0, 1)
        ]
        cells = " / ".join(f"{c['transitions']:,}" for c in at)
        assert f"| {method} | tiny | 0, 1 | {cells} |" in table
    assert cli(["report", "budgets", "--task", "push", f"tiny={out / 'results.csv'}", "--out", str(report)]) == 0
    assert "transitions at best.pt" in (report / "budgets.md").read_text(), "the file's folder holds its ledger"


def test_a_scored_runs_best_checkpoint_is_placed_at_its_best_score_not_its_running_return(tmp_path):
    """A run trained with score_episodes keeps best.pt by its deterministic score, logged only on
    scored rows: the ledger places the checkpoint at the highest score (the first on a tie), and a
    plain run's at its highest running return, as before."""
    from atla_ms.eval.ledger import Ledger, _training_curve
    from atla_ms.learners.config import TrainConfig

    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text(
        "iteration,transitions,train/running_return,train/checkpoint_score\n"
        "1,100,9.0,\n2,200,5.0,4.0\n3,300,6.0,\n4,400,7.0,4.0\n5,500,8.0,3.0\n"
    )
    training = _training_curve(run)
    assert training["checkpoint_score"] == [None, 4.0, None, 4.0, 3.0]
    protocol = AdaptationProtocol().to_record()
    entries = {
        name: {"config": TrainConfig(method="atla", seed=seed, score_episodes=episodes).to_dict(),
               "protocol": protocol, "training": training}
        for name, seed, episodes in (("scored", 0, 4), ("plain", 1, 0))
    }  # fmt: skip
    assert Ledger(tmp_path, entries).best_checkpoints() == {("atla", 0): 200, ("atla", 1): 100}


def test_a_single_seed_table_says_n_1(tmp_path):
    from atla_ms.eval.curves import Curve
    from atla_ms.eval.tables import markdown_table

    table = markdown_table([Curve("atla", 0, 0, "crowbar", [1.0, 2.0], eval_updates=[0, 2], eval_returns=[3.0, 4.0])])
    assert "4.0 (n = 1)" in table and "±" not in table


def test_adaptation_options_are_one_type_and_old_records_read_as_alg2(tmp_path):
    """The protocol carries the options as a field; its record is asdict; a record written
    before options were a type (flat, with adapt_lr) or before a field existed reads back with
    the paper's Alg. 2 value for what it lacks."""
    from dataclasses import asdict, fields

    options = AdaptationOptions(critic_anchor=10.0, critic_first_transitions=200, lr=1e-4)
    protocol = AdaptationProtocol(options=options)
    assert AdaptationProtocol.from_record(json.loads(json.dumps(protocol.to_record()))) == protocol
    for bad in (-1, float("nan")):
        with pytest.raises(ConfigError, match="critic anchor's weight must be 0 or more"):
            AdaptationOptions(critic_anchor=bad)
    with pytest.raises(ConfigError, match="unknown adaptation option learn='neither'"):
        AdaptationOptions(learn="neither")
    flat = {k: v for k, v in asdict(AdaptationProtocol()).items() if k != "options"}
    flat.update(adapt_lr=1e-4, warmup_transitions=200)  # a record of the first options, flat
    old = AdaptationProtocol.from_record(flat)
    assert old.options == replace(AdaptationOptions.alg2(), lr=1e-4, warmup_transitions=200)
    first_cut = AdaptationProtocol.from_record({"iterations": 10, "tools": ["crowbar"], "eval_seeds": [0]})
    assert first_cut.eval_episodes == 0 and first_cut.options == AdaptationOptions.alg2()
    assert first_cut.comparable(2) == replace(first_cut, eval_every=3).comparable(2), "no episodes: no schedule"
    assert first_cut.episodes_per_iteration is None, "a record without rounds adapted in the run's own"
    assert first_cut.comparable(2) == replace(first_cut, episodes_per_iteration=2).comparable(2)
    assert first_cut.comparable(2) != replace(first_cut, episodes_per_iteration=20).comparable(2)
    with pytest.raises(ConfigError, match="fields this version does not know: colour"):
        AdaptationProtocol.from_record({**flat, "colour": "red"})
    # every option reaches the command line under its own name, after a recipe word (the
    # project's default, or the paper's Alg. 2) whose values it changes
    from atla_ms.cli import parse, resolve

    def options(*argv):
        prog, command, rest = resolve(["evaluate", "run", *argv])
        return parse(command, rest, prog).protocol.options

    assert options() == AdaptationOptions() and options("alg2") == AdaptationOptions.alg2()

    # every command that adapts does so in the paper's 20-episode rounds unless told otherwise
    def parsed(*argv):
        prog, command, rest = resolve(list(argv))
        return parse(command, rest, prog)

    assert parsed("evaluate", "run").protocol.episodes_per_iteration == 20
    assert parsed("adapt", "run", "--mesh", "m.stl").episodes == parsed("video", "run", "--tool", "axe").episodes == 20
    flags = ["--learn", "critic", "--prior-fraction", "0.3", "--lr", "1e-4"]
    assert options("default", *flags) == replace(AdaptationOptions(), learn="critic", prior_fraction=0.3, lr=1e-4)
    assert options("alg2", *flags) == replace(AdaptationOptions.alg2(), learn="critic", prior_fraction=0.3, lr=1e-4)
    assert AdaptationOptions().changed == {"critic_first_rounds": 1}, (
        "the default: Alg. 2, the actor waiting out round 1"
    )
    assert {f.name for f in fields(AdaptationOptions)} >= {"prior_fraction", "freeze_encoder", "actor_anchor"}


def test_experiment_estimates_its_wall_time_and_shows_progress_over_runs(tmp_path, capsys):
    from atla_ms.eval.estimate import RunClock, episode_counts

    # 10 rounds of 2 exploration episodes, K = 40 at rounds 0, 5 and 10; none without K;
    # by default the paper's 20-episode rounds; None (older records) adapts with the run's own
    assert episode_counts(AdaptationProtocol(iterations=10, episodes_per_iteration=2), 5) == (20, 3 * 40)
    assert episode_counts(AdaptationProtocol(iterations=10, episodes_per_iteration=2, eval_episodes=0), 5) == (20, 0)
    assert episode_counts(AdaptationProtocol(iterations=10), 5) == (200, 3 * 40)
    assert episode_counts(AdaptationProtocol(iterations=10, episodes_per_iteration=None), 5) == (50, 3 * 40)

    exp = ExperimentConfig(
        methods=("sac",), seeds=2, budget="tiny", tools=TOOLS, test_tools=("crowbar",), rollout_workers=0
    )
    run_experiment(exp, tmp_path, progress=True)
    out = capsys.readouterr().out
    estimate = next(line for line in out.splitlines() if "estimate from a warm-up iteration" in line)
    assert "2 run(s), one after another: about" in estimate
    assert float(re.search(r"(\d+\.\d+) s per evaluation episode", estimate).group(1)) > 0, "measured, not assumed"
    assert "1/2 runs done (sac-seed0" in out and "about" in out.split("1/2 runs done")[1].splitlines()[0]
    assert "2/2 runs done (sac-seed1" in out
    run_experiment(exp, tmp_path, progress=True)
    assert "estimate from" not in capsys.readouterr().out, "nothing left to do: no warm-up"
    clock = RunClock(3)
    assert clock.finished("a", 0.1) == "[experiment] 1/3 runs done (a, 0 s)", "a run read back predicts nothing"
    assert clock.finished("b", 120.0).endswith("; about 2 min left")
    # Resumed: "a" had only its evaluation left (60 s expected), "b" and "c" a whole run (600 s).
    clock = RunClock(4, {"a": (0.0, 60.0), "b": (540.0, 60.0), "c": (540.0, 60.0), "d": (540.0, 60.0)})
    assert clock.finished("a", 90.0).endswith("; about 45 min left"), "1.5x slower than expected, on 1800 s"
    assert clock.finished("b", 300.0).endswith("; about 10 min left"), "the training run alone: 0.5x, on 1200 s"
