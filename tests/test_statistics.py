"""Aggregates with uncertainty: IQM, stratified-bootstrap intervals, probability of improvement."""

from __future__ import annotations

import numpy as np
import pytest

from atla_ms.eval.statistics import (
    iqm,
    iqm_interval,
    mean_interval,
    normal_interval,
    probability_of_improvement,
    signed_mean,
)


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm(np.array([0.0, 1.0, 2.0, 3.0, 100.0, -100.0, 4.0, 5.0])) == pytest.approx(2.5)
    assert iqm(np.array([7.0])) == 7.0


def test_intervals_cover_the_estimate_and_shrink_with_more_seeds():
    rng = np.random.default_rng(0)
    few = {(f"tool{t}", s): float(t + rng.normal()) for t in range(9) for s in range(3)}
    many = {(f"tool{t}", s): float(t + rng.normal()) for t in range(9) for s in range(30)}
    a, b = mean_interval(few), mean_interval(many)
    assert a.low <= a.estimate <= a.high and a.n == 27
    assert b.half_width < a.half_width
    assert iqm_interval(few).low <= iqm_interval(few).estimate <= iqm_interval(few).high


def test_a_tool_offset_does_not_widen_a_stratified_interval():
    """Resampling within tools: an easy and a hard tool with the same seed spread give the
    interval of that spread, not of the gap between the tools."""
    spread = {("easy", s): 100.0 + s for s in range(3)} | {("hard", s): 0.0 + s for s in range(3)}
    narrow = {("easy", s): 50.0 + s for s in range(3)} | {("hard", s): 50.0 + s for s in range(3)}
    assert mean_interval(spread).half_width == pytest.approx(mean_interval(narrow).half_width)


def test_probability_of_improvement_compares_every_run_with_every_run_per_tool():
    x = {("a", 0): 2.0, ("a", 1): 3.0, ("b", 0): 1.0, ("b", 1): 5.0}
    y = {("a", 0): 1.0, ("a", 1): 3.0, ("b", 0): 2.0, ("b", 1): 4.0}
    # tool a: 2>1, 2<3, 3>1, 3=3 -> 2.5/4; tool b: 1<2, 1<4, 5>2, 5>4 -> 2/4
    p = probability_of_improvement(x, y)
    assert p.estimate == pytest.approx((2.5 / 4 + 2 / 4) / 2)
    relabelled = {("a", 0): 3.0, ("a", 1): 2.0, ("b", 0): 5.0, ("b", 1): 1.0}
    assert probability_of_improvement(relabelled, y).estimate == p.estimate, "seed numbers do not pair runs"
    assert probability_of_improvement(x, x).estimate == pytest.approx(0.5)
    assert p.low <= p.estimate <= p.high
    with pytest.raises(ValueError, match="share no"):
        probability_of_improvement(x, {("c", 0): 1.0})


def test_one_seed_gives_no_interval():
    single = {(f"tool{t}", 0): float(t) for t in range(9)}
    interval = mean_interval(single)
    assert interval.low == interval.high == interval.estimate and "n = 9" in str(interval)
    assert signed_mean({k: v - 4 for k, v in single.items()}) == "+0.00 (n = 9)", "no interval of one point"
    assert signed_mean({(t, s): 1.0 + s for t in ("a", "b") for s in range(2)}).startswith("+1.50 [+")


def test_a_normal_interval_is_the_mean_plus_minus_two_standard_errors():
    values = [1.0, 2.0, 3.0, 4.0]
    interval = normal_interval(values)
    half = 1.96 * np.std(values, ddof=1) / 2
    assert (interval.estimate, interval.low, interval.high, interval.n) == pytest.approx(
        (2.5, 2.5 - half, 2.5 + half, 4)
    )
    assert str(interval) == f"2.50 [{2.5 - half:.2f}, {2.5 + half:.2f}]"
    assert str(normal_interval([3.0])) == "3.00 (n = 1)", "one value: no interval"


def _curves(row: str, level: float, rng: np.random.Generator, noise: float = 0.3) -> list:
    """Curves of a report row, ``atla`` or ``atla (random-language)``."""
    from atla_ms.eval.curves import Curve
    from atla_ms.learners.ablations import parse_label

    method, ablations = parse_label(row)
    return [
        Curve(
            method, seed, 0, tool, [0.0], eval_updates=[0, 5], eval_returns=[level + rng.normal(0, noise)] * 2,
            ablations=ablations,
        )
        for tool in ("crowbar", "faucet", "hammer")
        for seed in range(3)
    ]  # fmt: skip


def test_each_question_is_answered_against_the_papers_direction():
    from atla_ms.eval.questions import answers, questions_table

    rng = np.random.default_rng(0)
    curves = _curves("atla", 5.0, rng) + _curves("at", 3.0, rng, noise=0) + _curves("sac", 3.0, rng, noise=0)
    curves += _curves("sac-la", 3.0, rng)
    paper_says_atla_wins = {
        m: {t: (v, 0.1) for t in ("crowbar", "faucet", "hammer")}
        for m, v in (("atla", 10.0), ("at", 8.0), ("sac-la", 12.0), ("sac", 7.0))
    }
    by_pair = {(a.comparison.x, a.comparison.y): a for a in answers(curves, paper_says_atla_wins)}
    assert set(by_pair) == {("atla", "at"), ("atla", "sac-la"), ("at", "sac"), ("sac-la", "sac")}, "no tinyla, no xl"
    assert by_pair["atla", "at"].verdict == "reproduced"  # the paper: +2, ours: +2
    assert by_pair["atla", "at"].paper_difference == pytest.approx(2.0)
    assert by_pair["atla", "sac-la"].verdict == "not reproduced"  # the paper: SAC-LA ahead by 2; ours: ATLA
    assert by_pair["at", "sac"].verdict == "inconclusive"  # the paper: +1; ours: level, P = 0.5 [0.5, 0.5]
    assert by_pair["atla", "at"].difference == pytest.approx(2.0, abs=0.4)
    assert by_pair["atla", "at"].improvement["best"].estimate == 1.0
    # Without the paper's figures (an ablation) the claim is that X beats Y.
    assert {(a.comparison.x, a.comparison.y): a.verdict for a in answers(curves)}["atla", "sac-la"] == "reproduced"
    table = questions_table(curves, paper_says_atla_wins)
    assert table.count("\n") == 2 + 4 and "| Q1 | atla vs at |" in table and "**not reproduced**" in table
    assert str(by_pair["at", "sac"].improvement["best"]) == "0.50 [0.50, 0.50]", "all ties: an interval, of width 0"
    assert questions_table(_curves("atla", 5.0, rng)) == "", "one method: nothing to compare"
    blurred = {m: {t: (v, 4.0) for t, (v, _) in row.items()} for m, row in paper_says_atla_wins.items()}
    blurred_verdicts = {(a.comparison.x, a.comparison.y): a.verdict for a in answers(curves, blurred)}
    assert blurred_verdicts["atla", "at"] == "no clear direction in the paper (atla ahead here)"
    assert blurred_verdicts["at", "sac"] == "no clear direction in the paper (level here)"
    one_seed = [c for c in curves if c.train_seed == 0]
    assert {a.verdict for a in answers(one_seed, paper_says_atla_wins)} == {"inconclusive (one seed)"}


def test_an_ablation_is_compared_within_itself_and_with_its_base():
    from atla_ms.eval.questions import answers

    rng = np.random.default_rng(1)
    curves = _curves("atla", 5.0, rng) + _curves("at", 3.0, rng) + _curves("atla (random-language)", 3.0, rng)
    curves += _curves("at (random-language)", 3.0, rng) + _curves("sac", 2.0, rng)
    by_pair = {(a.comparison.x, a.comparison.y): a for a in answers(curves, {})}
    assert set(by_pair) == {
        ("atla", "at"),
        ("at", "sac"),
        ("atla (random-language)", "at (random-language)"),
        ("atla", "atla (random-language)"),
        ("at", "at (random-language)"),
    }
    assert by_pair["atla", "atla (random-language)"].verdict == "reproduced", "the claim: the ablation hurts"
    assert by_pair["atla (random-language)", "at (random-language)"].verdict == "inconclusive"
    assert by_pair["atla (random-language)", "at (random-language)"].paper_difference is None, "not the paper's setting"
    # A tool that only one method ran is left out of all three figures of a comparison.
    extra = [c for c in _curves("sac", 9.0, rng) if c.tool == "crowbar"]
    for c in extra:
        c.tool = "spoon"
    at_sac = {(a.comparison.x, a.comparison.y): a for a in answers(curves + extra, {})}["at", "sac"]
    assert at_sac.difference == pytest.approx(by_pair["at", "sac"].difference)
    # Two ablations stacked: each is judged against the label without it.
    from atla_ms.eval.questions import comparisons_for
    from atla_ms.learners.ablations import parse_label

    stacked = {"atla", "atla (no-meta-buffer)", "atla (no-meta-buffer, crowbar-single-sentence)"}
    pairs = {parse_label(row) for row in stacked}
    ablations = {(c.x, c.y, c.asks) for c, _ in comparisons_for(pairs) if c.question == "ablation"}
    assert ablations == {
        ("atla", "atla (no-meta-buffer)", "the ablation no-meta-buffer hurts"),
        (
            "atla (no-meta-buffer)",
            "atla (no-meta-buffer, crowbar-single-sentence)",
            "the ablation crowbar-single-sentence hurts",
        ),
    }


def test_compare_protocols_pairs_the_same_runs_adapted_two_ways(tmp_path, capsys):
    """`atla-ms report compare`: per method, the paired difference of the variant from the
    base on each (tool, seed), and how many curves end below their start."""
    from atla_ms.cli import main as cli
    from atla_ms.eval.curves import Curve
    from atla_ms.eval.results_file import write_results_csv

    def curves(final: float) -> list:
        return [
            Curve("atla", seed, 0, tool, [0.0], eval_updates=[0, 5], eval_returns=[5.0 + seed, final + seed])
            for tool in ("crowbar", "faucet", "hammer")
            for seed in range(3)
        ]

    base, variant = (
        write_results_csv(tmp_path / "base.csv", curves(4.0)),
        write_results_csv(tmp_path / "v.csv", curves(6.0)),
    )
    assert cli(["report", "compare", str(base), str(variant), "--out", str(tmp_path / "t.md")]) == 0
    printed = capsys.readouterr().out
    assert (tmp_path / "t.md").read_text() in printed
    row = next(line for line in printed.splitlines() if line.startswith("| atla |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:] == [
        "9",
        "6.00 / 6.00",
        "5.00",
        "7.00",
        "9/9",
        "0/9",
        "+2.00 [+2.00, +2.00]",
        "+1.00 [+1.00, +1.00]",
    ]
    assert cli(["report", "compare", str(base), str(tmp_path / "none.csv")]) == 2
    assert capsys.readouterr().err.strip() == f"error: no such results file: {tmp_path / 'none.csv'}"


def test_ablation_per_tool_compares_each_tool_as_the_paper_does(tmp_path, capsys):
    """`atla-ms report ablation`: per tool the seeds' means, the relative change and the
    seeds where the ablation is below; pooled, the mean paired difference."""
    from atla_ms.cli import main as cli
    from atla_ms.eval.curves import Curve
    from atla_ms.eval.results_file import write_results_csv

    def curves(ablations: tuple, lift) -> list:  # lift(tool, seed): added to the zero-shot reward
        return [
            Curve(
                "atla", seed, 0, tool, [0.0], eval_updates=[0, 5], eval_returns=[5.0 + seed + lift(tool, seed), 1.0],
                ablations=ablations,
            )
            for tool in ("crowbar", "faucet")
            for seed in range(3)
        ]  # fmt: skip

    base = write_results_csv(tmp_path / "base.csv", curves((), lambda tool, seed: 0.0))
    edited = {"crowbar": lambda seed: -1.0, "faucet": lambda seed: 3.0 if seed == 0 else 0.0}
    ablation = write_results_csv(
        tmp_path / "ablation.csv", curves(("no-meta-buffer",), lambda tool, seed: edited[tool](seed))
    )
    assert cli(["report", "ablation", str(base), str(ablation)]) == 0
    printed = capsys.readouterr().out
    rows = {
        line.split("|")[1].strip(): [c.strip() for c in line.strip("|").split("|")] for line in printed.splitlines()
    }
    assert rows["tool, best (paper's metric)"][2] == "atla (no-meta-buffer)"
    assert rows["crowbar"][1:5] == ["6.00", "5.00", "-17%", "3/3"]
    assert rows["faucet"][1:5] == ["6.00", "7.00", "+17%", "0/3"]
    assert rows["all 2 tools"][1:5] == ["6.00", "6.00", "+0%", "3/6"]
    assert rows["all 2 tools"][5].startswith("paired difference +0.00 [")
    assert cli(["report", "ablation", str(base), str(base)]) == 2
    assert "expected one ablation of atla in the ablation file" in capsys.readouterr().err


def test_training_curves_are_remade_from_their_csv(tmp_path, capsys):
    """`atla-ms report training`: the runs' running returns into one CSV, and the same plot
    from the CSV alone; a folder without metrics.csv is a one-line error."""
    from atla_ms.cli import main as cli

    for name, values in (("atla-seed0", (1.0, 2.0)), ("atla-no-meta-buffer-seed0", (0.5, 0.75))):
        run = tmp_path / name
        run.mkdir()
        rows = "".join(f"{i + 1},crowbar,{10 * (i + 1)},{250 * (i + 1)},{v}\n" for i, v in enumerate(values))
        (run / "metrics.csv").write_text("iteration,tool,episodes,transitions,train/running_return\n" + rows)
    runs = [str(tmp_path / "atla-seed0"), str(tmp_path / "atla-no-meta-buffer-seed0")]
    out, png, again = tmp_path / "curves.csv", tmp_path / "a.png", tmp_path / "b.png"
    assert cli(["report", "training", *runs, "--csv", str(out), "--png", str(png)]) == 0
    assert out.read_text().splitlines()[1:3] == ["atla-seed0,1,250,1.0", "atla-seed0,2,500,2.0"]
    assert cli(["report", "training", "--csv", str(out), "--png", str(again)]) == 0
    assert png.read_bytes() == again.read_bytes(), "the same plot from the CSV alone"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli(["report", "training", str(empty), "--csv", str(out)]) == 2
    assert "has no metrics.csv" in capsys.readouterr().err
