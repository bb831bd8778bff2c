"""Experiments fanned out over a simulated Ray cluster (``ray.cluster_utils.Cluster``, two
nodes of 2 CPUs, each trial needing 2), and the same experiment locally with Tune giving the
sequential driver's results. The cluster runs in a process of its own
(tests/cluster_trials.py)."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from atla_ms.eval.experiment import ExperimentConfig, run_experiment
from atla_ms.eval.records import timing

SCRIPT = Path(__file__).with_name("cluster_trials.py")


def _cluster_experiment(out: Path) -> str:
    result = subprocess.run([sys.executable, str(SCRIPT), str(out)], capture_output=True, text=True, timeout=500)
    assert result.returncode == 0 and "DONE" in result.stdout, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout


def _result_keys(path: Path) -> list[tuple]:
    with open(path, newline="") as f:
        return [(r["method"], r["train_seed"], r["eval_seed"], r["tool"], r["iteration"]) for r in csv.DictReader(f)]


@pytest.mark.slow
def test_two_trials_share_a_cluster_and_one_whose_node_dies_resumes_from_its_checkpoint(tmp_path):
    stdout = _cluster_experiment(tmp_path)
    first = [timing(tmp_path / "runs" / name)["attempts"][0] for name in ("at-seed0", "sac-seed0")]
    assert first[0]["node"] != first[1]["node"], "each trial's placement group packs one node"
    ends = [a["end"] if a["end"] is not None else float("inf") for a in first]  # the removed node's attempt never ended
    assert first[0]["start"] < ends[1] and first[1]["start"] < ends[0], "the two trials overlapped in time"
    removed = next(line.split() for line in stdout.splitlines() if line.startswith("REMOVED"))
    name, node, at_iteration = removed[1], removed[2], int(removed[3])
    record = timing(tmp_path / "runs" / name)
    assert len(record["attempts"]) == 2 and record["attempts"][0]["node"] == node
    assert record["attempts"][0]["end"] is None, "the first attempt died with its node"
    assert record["attempts"][1]["node"] != node and record["attempts"][1]["end"] is not None
    # Removed once iteration k was logged: its checkpoint holds k or (if the row came first) k - 1.
    assert record["resumed_from"] and record["resumed_from"][0] >= at_iteration - 1 >= 1, "resumed, not restarted"
    metrics = (tmp_path / "runs" / name / "metrics.csv").read_text().strip().splitlines()[1:]
    assert [int(line.split(",")[0]) for line in metrics] == list(range(1, 6)), "each iteration logged once"
    keys = _result_keys(tmp_path / "results.csv")
    assert {k[0] for k in keys} == {"at", "sac"} and len(keys) == len(set(keys)), "complete and duplicate-free"


@pytest.mark.slow
def test_concurrent_runs_locally_give_the_sequential_results(ray_local, tmp_path, monkeypatch):
    from atla_ms.eval.experiment import experiment_trials
    from atla_ms.eval.fanout import _stream_results

    common = dict(methods=("at", "sac"), seeds=1, budget="tiny", tools=("hammer", "wrench"), test_tools=("crowbar",))
    run_experiment(ExperimentConfig(**common, rollout_workers=0), tmp_path / "sequential", progress=False)
    monkeypatch.chdir(tmp_path)  # a relative report folder: trials run in working directories of their own
    ctrl_c = signal.getsignal(signal.SIGINT)
    run_experiment(ExperimentConfig(**common, rollout_workers=0, concurrent_runs=2), Path("tune"), progress=False)
    assert signal.getsignal(signal.SIGINT) is ctrl_c, "Tune's Ctrl-C handler does not outlive the experiment"
    sequential, tuned = ((tmp_path / d / "results.csv").read_text() for d in ("sequential", "tune"))
    assert tuned == sequential
    streamed = {}
    trials = experiment_trials(ExperimentConfig(**common, rollout_workers=0), tmp_path / "tune")
    _stream_results(trials, streamed.update).on_trial_complete(0, [], None)
    streamed_curves = [c for curves in streamed.values() for c in curves]
    assert {c.method for c in streamed_curves} == {"at", "sac"}, "partial results cover runs finished earlier too"
    again = run_experiment(
        ExperimentConfig(**common, rollout_workers=0, concurrent_runs=2), tmp_path / "tune", progress=False
    )
    assert Path(again["results"]).read_text() == sequential, "a finished experiment is read back, not rerun"
    assert all(len(timing(tmp_path / "tune" / "runs" / n)["attempts"]) == 1 for n in ("at-seed0", "sac-seed0"))


ROOT = Path(__file__).resolve().parents[1]


def _submitted(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """cluster/submit.sh with a stand-in ``ray`` that records the command it was given."""
    fake = tmp_path / "ray"
    fake.write_text('#!/usr/bin/env bash\nprintf "%s\\n" "$@" > "$RECORD"\n')
    fake.chmod(0o755)
    env = {"PATH": "/usr/bin:/bin", "RAY": str(fake), "RECORD": str(tmp_path / "args")}
    return subprocess.run(["bash", str(ROOT / "cluster" / "submit.sh"), *args], env=env, capture_output=True, text=True)


@pytest.mark.slow
def test_submit_script_sends_a_whole_experiment_as_one_ray_job(tmp_path):
    result = _submitted(tmp_path, "experiment", "--task", "push", "--concurrent-runs", "12", "--out", "/data/x")
    assert result.returncode == 0, result.stderr
    job = ["job", "submit", "--working-dir", ".", "--runtime-env", "cluster/runtime_env.yaml", "--", "atla-ms"]
    sent = [*job, "experiment", "--task", "push", "--concurrent-runs", "12", "--out", "/data/x"]
    assert (tmp_path / "args").read_text().split() == sent
    no_out = _submitted(tmp_path, "experiment", "--task", "push")
    assert no_out.returncode == 2 and "needs --out PATH" in no_out.stderr
    assert _submitted(tmp_path, "--task", "push").returncode == 0
    assert (tmp_path / "args").read_text().split() == [*job, "train", "--task", "push"], "options alone: train"
    wrong = _submitted(tmp_path, "evaluate")
    assert wrong.returncode == 2 and "usage: cluster/submit.sh [train|experiment]" in wrong.stderr


def test_dockerfile_installs_with_setup_and_warms_real_commands():
    """No image registry or Docker daemon is reachable here, so the image is not built in
    tests: this checks what it runs exists (docs/scaling.md says how to build and push it)."""
    from atla_ms.cli import parse, resolve

    text = (ROOT / "cluster" / "Dockerfile").read_text()
    assert text.splitlines()[[line.startswith("FROM") for line in text.splitlines()].index(True)].endswith("bookworm")
    assert "bash scripts/setup.sh" in text and (ROOT / "scripts" / "setup.sh").is_file()
    for command in ("language embed", "doctor --quiet"):
        assert f"atla-ms {command}" in text
        prog, found, rest = resolve(command.split())  # an unknown command is a UsageError
        parse(found, rest, prog)
    assert "image: atla-ms:latest" in (ROOT / "cluster" / "rayjob.yaml").read_text()


def test_a_run_too_big_for_any_node_is_refused(ray_local, tmp_path):
    import pytest

    from atla_ms.errors import ConfigError

    exp = ExperimentConfig(methods=("at", "sac"), seeds=1, budget="tiny", rollout_workers=2, concurrent_runs=2)
    with pytest.raises(ConfigError, match="each run needs 3 CPUs on one node .* lower --rollout-workers to 1"):
        run_experiment(exp, tmp_path, progress=False)
