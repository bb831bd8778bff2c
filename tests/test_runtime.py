"""The Ray runtime on a real local instance: distributed training, equivalence with the
in-process driver, weight versioning, fault injection, multi-node placement, ray job submit."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from atla_ms.learners import Mode, Run, TrainConfig, start_trainer
from atla_ms.runtime import RayRuntime, RuntimeConfig

TOOLS = ["hammer", "wrench"]
REPO = Path(__file__).resolve().parents[1]


def config(method: str = "atla", **kw) -> TrainConfig:
    kw.setdefault("iterations", 2)
    return TrainConfig(
        method=method,
        episodes_per_collect=2,
        tools=TOOLS,
        descriptions_per_tool=4,
        base_iterations=2,
        **kw,
    )


def new_trainer(cfg: TrainConfig, run_dir: Path, runtime: RayRuntime | None = None):
    return start_trainer(Run.create(cfg, run_dir, progress=False), runtime, progress=False)


def buffer_arrays(run_dir: Path) -> dict[str, np.ndarray]:
    """The run's saved replay buffer, as ``<episode>/<field>`` arrays."""
    from atla_ms.learners.buffer_store import BufferStore
    from atla_ms.learners.buffers import ReplayBuffer

    buffer = BufferStore(run_dir / "checkpoints" / "buffer").load(ReplayBuffer())
    arrays = {}
    for i, e in enumerate(buffer.episodes):
        arrays.update({f"{i}/obs/{k}": v for k, v in e.obs.items()})
        arrays.update(
            {f"{i}/{k}": getattr(e, k) for k in ("actions", "rewards", "terminated", "truncated", "language")}
        )
        arrays[f"{i}/tool"] = np.array(e.tool)
    return arrays


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_ray_job_submit_end_to_end(tmp_path):
    """A head of its own (own ports, temp dir and process group, so that it meets no other Ray
    instance, the session's shared one included, and stopping it touches none), a job
    submitted through the real CLI, SUCCEEDED, the run on disk."""
    ray_bin = str(Path(sys.executable).with_name("ray"))
    port, dashboard, agent = _free_port(), _free_port(), _free_port()
    env = dict(os.environ, RAY_API_SERVER_ADDRESS=f"http://127.0.0.1:{dashboard}")
    import tempfile

    ray_tmp = tempfile.mkdtemp(prefix="rj", dir="/tmp")  # short: Ray's socket paths must stay under 107 bytes
    log = Path(ray_tmp) / "head.log"
    head = subprocess.Popen(
        [
            ray_bin,
            "start",
            "--head",
            "--block",
            f"--port={port}",
            "--node-ip-address=127.0.0.1",
            "--num-cpus=2",
            "--include-dashboard=true",
            "--dashboard-host=127.0.0.1",
            f"--dashboard-port={dashboard}",
            # Not the default 52365: another Ray instance on the machine (an experiment
            # running) holds it, and the head's job agent would then never come up.
            f"--dashboard-agent-listen-port={agent}",
            f"--temp-dir={ray_tmp}",
            "--disable-usage-stats",
        ],
        stdout=open(log, "w"),  # noqa: SIM115 - the head outlives this call; the file is its log for the whole test
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
    )
    try:
        import re

        deadline = time.time() + 180
        while time.time() < deadline:  # Ray may move the dashboard to another port: read where it went
            found = re.search(
                r"view the dashboard at\s*\n.*?127\.0\.0\.1:(\d+)", re.sub(r"\x1b\[[0-9;]*m", "", log.read_text())
            )
            if found:
                dashboard = int(found.group(1))
                break
            time.sleep(1)
        env["RAY_API_SERVER_ADDRESS"] = f"http://127.0.0.1:{dashboard}"
        run_dir = tmp_path / "job-run"
        entry = (
            f"{sys.executable} -m atla_ms.cli train --task push --method at --iterations 1 --episodes-per-collect 1 "
            f"--tools hammer --base-iterations 1 --rollout-workers 1 --run-dir {run_dir}"
        )
        command = [
            ray_bin,
            "job",
            "submit",
            "--submission-id",
            "atla-ms-test-job",
            "--working-dir",
            str(REPO),
            "--runtime-env-json",
            json.dumps({"excludes": [".venv", ".git", "runs", "docs", "*.mp4"]}),
            "--",
            *entry.split(),
        ]
        deadline = time.time() + 240
        while True:  # the head's job agent needs a moment after start
            submit = subprocess.run(command, capture_output=True, text=True, timeout=420, env=env)
            output = submit.stdout + submit.stderr
            if (
                submit.returncode == 0
                or time.time() > deadline
                or not any(m in output for m in ("No available agent", "Connection refused", "Failed to connect"))
            ):
                break
            time.sleep(3)
        assert submit.returncode == 0, output[-3000:]
        from ray.job_submission import JobStatus, JobSubmissionClient

        client = JobSubmissionClient(f"http://127.0.0.1:{dashboard}")
        assert client.get_job_status("atla-ms-test-job") == JobStatus.SUCCEEDED
        assert "done: 1 iterations" in client.get_job_logs("atla-ms-test-job")
        assert (run_dir / "checkpoints" / "last.pt").is_file() and (run_dir / "metrics.csv").is_file()
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        head.wait(timeout=120)
        import shutil

        shutil.rmtree(ray_tmp, ignore_errors=True)


def test_the_learner_actor_serves_the_learners_own_methods(ray_local, tmp_path):
    """Ray serves inherited methods: the actor class adds only publishing, no forwarding list."""
    import pytest
    import ray

    run = Run.build(config("at"), tmp_path, progress=False)
    learner = RayRuntime(RuntimeConfig(rollout_workers=0)).start_learner(run.learner_spec(), Mode.META)
    try:
        learner.begin_tool()
        learner.begin_adaptation()
        assert learner.buffer_sizes() == {"meta": 0, "base": 0}
        assert learner.parameter_counts()["total"] == 107_272
        (lineage, version), ref = learner.published()
        assert version == 0 and ray.get(ref[0]).shape == (39_686,)
        with pytest.raises(AttributeError, match="has no method 'magic'"):
            learner.magic()
    finally:
        ray.kill(learner.actor, no_restart=True)


@pytest.mark.slow
def test_distributed_run_matches_the_in_process_driver(ray_local, tmp_path):
    local = new_trainer(config(), tmp_path / "local")
    local.train()
    local.close()
    runtime = RayRuntime(RuntimeConfig(rollout_workers=1))
    remote = new_trainer(config(), tmp_path / "ray", runtime)
    remote.train()
    remote.close()
    for name in (
        "config.json",
        "metrics.csv",
        "checkpoints/last.pt",
        "checkpoints/best.pt",
        "checkpoints/buffer/manifest.json",
    ):
        assert (tmp_path / "ray" / name).is_file(), name
    assert list((tmp_path / "ray" / "tb").iterdir())
    a, b = buffer_arrays(tmp_path / "local"), buffer_arrays(tmp_path / "ray")
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), f"transitions differ in {key}"
    assert remote.transitions == local.transitions == 2 * 2 * 2 * 25


def test_scoring_checkpoints_on_workers_matches_the_in_process_scores(ray_local, tmp_path):
    """best.pt by deterministic episodes on the training tools: the worker scores the weights
    the learner has published after the iteration, as the in-process driver scores its own
    (with one worker both collect the same episodes, so the scores are equal)."""
    scored = config(score_episodes=1, score_every=1)
    runs = {}
    for name, runtime in (("local", None), ("ray", RayRuntime(RuntimeConfig(rollout_workers=1)))):
        trainer = new_trainer(scored, tmp_path / name, runtime)
        trainer.train()
        trainer.close()
        with open(tmp_path / name / "metrics.csv", newline="") as f:
            runs[name] = [r["train/checkpoint_score"] for r in csv.DictReader(f)]
    assert runs["local"] == runs["ray"] and all(runs["local"]), "a score at every iteration, the same on both"


@pytest.mark.slow
def test_two_workers_complete_a_run_with_exact_counts(ray_local, tmp_path):
    runtime = RayRuntime(RuntimeConfig(rollout_workers=2))
    trainer = new_trainer(config("sac-la"), tmp_path / "run", runtime)
    trainer.train()
    assert trainer.episodes == 2 * 2 * 2
    assert trainer.transitions == sum(1 for _ in range(trainer.episodes)) * 25
    rows = (tmp_path / "run" / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[-1].split(",")[0] == "2"
    trainer.close()


@pytest.mark.slow
def test_workers_never_act_with_stale_weights_and_fetch_only_when_stale(ray_local, tmp_path):
    import ray

    runtime = RayRuntime(RuntimeConfig(rollout_workers=1))
    trainer = new_trainer(config("at"), tmp_path / "run", runtime)
    try:
        collector, learner = runtime.collector, trainer.learner
        worker = collector.workers[0]
        collector.collect("hammer", 1, seed=1)
        assert collector.weight_fetches == 1
        collector.collect("hammer", 1, seed=2)
        assert collector.weight_fetches == 1, "no fetch while the version is current"
        learner.begin_tool()
        learner.begin_adaptation()
        learner.add_episodes(collector.collect("hammer", 1, seed=3))
        learner.base_update()
        version, _ = learner.published()
        collector.collect("hammer", 1, seed=4)
        assert collector.weight_fetches == 2 and ray.get(worker.version_seen.remote()) == version
    finally:
        trainer.close()


@pytest.mark.slow
def test_overlapped_collection_uses_weights_one_round_stale_and_matches_in_process(ray_local, tmp_path):
    """Multi-task baselines with overlap: round r+1 is in flight while the learner updates on
    round r, so it carries the weights from before that update. Two rounds per iteration and
    two iterations: versions 0, 0 | 2, 2 (two fetches) instead of 0, 1 | 2, 3 (four)."""
    local = new_trainer(config("sac", overlap_collection=True), tmp_path / "local")
    local.train()
    local.close()
    runtime = RayRuntime(RuntimeConfig(rollout_workers=1))
    remote = new_trainer(config("sac", overlap_collection=True), tmp_path / "ray", runtime)
    remote.train()
    remote.close()
    assert runtime.collector.weight_fetches == 2
    a, b = buffer_arrays(tmp_path / "local"), buffer_arrays(tmp_path / "ray")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a), (
        "the in-process driver overlaps the same way"
    )
    sequential = new_trainer(config("sac"), tmp_path / "sequential")
    sequential.train()
    sequential.close()
    c = buffer_arrays(tmp_path / "sequential")
    assert any(not np.array_equal(a[k], c[k]) for k in a if k.endswith("actions")), "stale weights act differently"


@pytest.mark.slow
def test_killing_a_rollout_worker_mid_run_loses_and_duplicates_nothing(ray_local, tmp_path):
    import ray

    reference = new_trainer(config("at", iterations=3), tmp_path / "reference")
    reference.train()
    reference.close()
    runtime = RayRuntime(RuntimeConfig(rollout_workers=1))
    trainer = new_trainer(config("at", iterations=3), tmp_path / "killed", runtime)
    collector = runtime.collector
    pid = ray.get(collector.workers[0].pid.remote())
    submit, submitted, killers = collector.submit, [], []

    def submit_then_kill(*args, **kwargs):
        """The third request is killed while in flight (a 2-episode request takes over 0.5 s
        here), so the kill lands on a request, not between two."""
        pending = submit(*args, **kwargs)
        submitted.append(pending)
        if len(submitted) == 3:
            killers.append(threading.Timer(0.2, os.kill, (pid, signal.SIGKILL)))
            killers[0].start()
        return pending

    collector.submit = submit_then_kill
    trainer.train()
    killers[0].join()
    trainer.close()
    assert runtime.collector.reissued >= 1, "the kill must have cost a request"
    assert trainer.episodes == reference.episodes == 3 * 2 * 2
    a, b = buffer_arrays(tmp_path / "reference"), buffer_arrays(tmp_path / "killed")
    assert a.keys() == b.keys(), "same episodes stored: none lost, none twice"
    # Same seeds, so the same starts and descriptions; a restarted worker's fresh PhysX scene
    # may still differ in the last bits from a long-lived one, so trajectories are not compared.
    assert all(np.array_equal(a[k], b[k]) for k in a if k.endswith("/language"))


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    """A one-iteration run of a method and its trained SAC state, trained once for the module's
    adaptation tests (they read the run and the state, never write them)."""
    made: dict[str, tuple[Run, dict]] = {}

    def get(method: str = "atla") -> tuple[Run, dict]:
        if method not in made:
            trainer = new_trainer(config(method, iterations=1), tmp_path_factory.mktemp(method) / method)
            trainer.train()
            trainer.close()
            made[method] = trainer.run, trainer.run.trained_sac_state()
        return made[method]

    return get


def test_adaptation_on_one_worker_matches_the_in_process_adaptation(ray_local, trained_run):
    """Two jobs in a row on one worker, each with its own learner actor: the same episodes and
    the same adapted networks as in-process. The second job's learner starts again at
    version 0, so a worker that went by version numbers alone would act with the first job's weights.
    A third job keeps its best round: the worker evaluates the final point with the kept weights."""
    from atla_ms.learners.adaptation import EvaluationPlan
    from atla_ms.learners.adaptation_options import AdaptationOptions
    from atla_ms.learners.local_adaptation import adapt
    from atla_ms.learners.rollout import make_collection_env
    from atla_ms.runtime import RayAdaptation

    run, trained = trained_run()
    jobs = [("crowbar", 0), ("trowel", 1)]
    plan = EvaluationPlan(episodes=2, every=1)
    env = make_collection_env("push", "state", ["crowbar"])
    try:
        local = [adapt(run, trained, t, env, iterations=2, seed=s, keep_state=True, plan=plan) for t, s in jobs]
    finally:
        env.close()
    keep = AdaptationOptions(keep_best_round=True)
    env = make_collection_env("push", "state", ["crowbar"])
    try:
        local_kept = adapt(run, trained, "crowbar", env, iterations=3, seed=2, keep_state=True, plan=plan, options=keep)
    finally:
        env.close()
    adaptation = RayAdaptation(run, RuntimeConfig(rollout_workers=1))
    try:
        remote = adaptation.run(trained, jobs, iterations=2, keep_state=True, plan=plan)
        [remote_kept] = adaptation.run(
            trained, [("crowbar", 2)], iterations=3, keep_state=True, plan=plan, options=keep
        )
    finally:
        adaptation.close()
    # the round kept, its weights, and the final point evaluated with them, alike on a worker
    assert local_kept.kept_round == remote_kept.kept_round == int(np.argmax(local_kept.returns))
    assert local_kept.eval_returns == remote_kept.eval_returns and all(r.kept_round is None for r in remote)
    assert local_kept.sac_state["updates"] == remote_kept.sac_state["updates"]
    for a, b in zip(local, remote):
        assert (a.tool, a.seed, a.transitions) == (b.tool, b.seed, b.transitions) == (a.tool, a.seed, 2 * 2 * 25)
        assert a.returns == b.returns and a.successes == b.successes
        assert a.eval_updates == b.eval_updates == [0, 1, 2] and a.eval_returns == b.eval_returns
        assert a.sac_state["updates"] == b.sac_state["updates"]
        for key in ("policy", "critic"):
            for name, tensor in a.sac_state[key].items():
                assert torch.equal(tensor, b.sac_state[key][name]), f"{key}.{name} differs"


@pytest.mark.slow
def test_adaptation_jobs_run_concurrently_on_two_workers(ray_local, trained_run):
    import ray

    from atla_ms.eval.protocol import AdaptationProtocol
    from atla_ms.runtime import RayAdaptation

    run, trained = trained_run("at")
    done = []
    adaptation = RayAdaptation(run, RuntimeConfig(rollout_workers=2))
    pids = {ray.get(w.pid.remote()) for w in adaptation.workers}
    protocol = AdaptationProtocol(iterations=2, episodes_per_iteration=1, tools=("crowbar", "trowel", "spatula"))
    jobs = [(t, 0) for t in protocol.tools]
    try:
        results = adaptation.run(
            trained, jobs, iterations=protocol.iterations, episodes=protocol.episodes_per_iteration, on_done=done.append
        )
    finally:
        adaptation.close()
    assert len(pids) == 2
    assert [r.tool for r in results] == ["crowbar", "trowel", "spatula"], "results in job order"
    assert sorted(r.tool for r in done) == sorted(r.tool for r in results), "each job reported once"
    assert all(r.transitions == 2 * 1 * 25 and len(r.returns) == 2 for r in results)


@pytest.mark.slow
def test_adaptation_survives_a_killed_rollout_worker(ray_local, trained_run, monkeypatch):
    """With language: the restarted worker gets the embedding table again from the re-issued
    request. The kill lands on the third request while it is in flight."""
    import ray

    from atla_ms.runtime import RayAdaptation
    from atla_ms.runtime.collector import RayCollector

    run, trained = trained_run("atla")
    adaptation = RayAdaptation(run, RuntimeConfig(rollout_workers=1))
    pid = ray.get(adaptation.workers[0].pid.remote())
    submit, submitted, killers = RayCollector.submit, [], []

    def submit_then_kill(self, *args, **kwargs):
        pending = submit(self, *args, **kwargs)
        submitted.append(pending)
        if len(submitted) == 3:
            killers.append(threading.Timer(0.2, os.kill, (pid, signal.SIGKILL)))
            killers[0].start()
        return pending

    monkeypatch.setattr(RayCollector, "submit", submit_then_kill)
    try:
        (result,) = adaptation.run(trained, [("crowbar", 0)], iterations=8)
    finally:
        for killer in killers:
            killer.join()
        adaptation.close()
    assert adaptation.reissued >= 1, "the kill must have cost a request"
    assert len(result.returns) == 8 and result.transitions == 8 * 2 * 25, "every iteration's episodes, once"


@pytest.mark.slow
def test_a_worker_that_cannot_start_fails_the_collection_with_its_reason(ray_local, tmp_path):
    import pytest
    import ray

    from atla_ms.runtime.collector import RayCollector
    from atla_ms.runtime.rollout_worker import RolloutWorker

    run = Run.build(config("at"), tmp_path / "run", progress=False)
    learner = RayRuntime(RuntimeConfig(rollout_workers=1)).start_learner(run.learner_spec(), Mode.META)
    broken = (
        ray.remote(RolloutWorker)
        .options(num_cpus=0, max_restarts=-1)
        .remote("nope", "state", TOOLS, run.spec, None, run.action_dim, 128)
    )
    try:
        with pytest.raises(RuntimeError, match="kept dying.*unknown task 'nope'"):
            RayCollector([broken], learner, None, retry_wait_s=0.1, max_retries=2).collect("hammer", 1, seed=0)
    finally:
        ray.kill(broken, no_restart=True)
        ray.kill(learner.actor, no_restart=True)


def _cli(*args: str, env=None, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "atla_ms.cli", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        **kw,
    )


@pytest.mark.slow
def test_killed_driver_resumes_from_its_last_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    args = [
        "train",
        "--task",
        "push",
        "--method",
        "sac",
        "--iterations",
        "6",
        "--episodes-per-collect",
        "1",
        "--tools",
        *TOOLS,
        "--base-iterations",
        "1",
        "--rollout-workers",
        "0",
        "--run-dir",
        str(run_dir),
    ]
    proc = _cli(*args)
    deadline = time.time() + 240
    while time.time() < deadline:
        rows = (run_dir / "metrics.csv").read_text().strip().splitlines() if (run_dir / "metrics.csv").exists() else []
        if len(rows) >= 3 and (run_dir / "checkpoints" / "last.pt").exists():
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    resumed = _cli("train", "--resume", str(run_dir), "--rollout-workers", "0")  # in-process, as it ran
    out, _ = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, out
    assert "done: 6 iterations" in out
    iterations = [int(line.split(",")[0]) for line in (run_dir / "metrics.csv").read_text().strip().splitlines()[1:]]
    assert iterations == [1, 2, 3, 4, 5, 6], "each iteration logged once"


MULTINODE = r"""
import json, sys, ray
from ray.cluster_utils import Cluster
from atla_ms.learners import Run, TrainConfig, start_trainer
from atla_ms.runtime import RayRuntime, RuntimeConfig
cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "resources": {"learner": 1}})
cluster.add_node(num_cpus=2, resources={"rollout": 2})
ray.init(address=cluster.address, log_to_driver=False)
runtime_cfg = RuntimeConfig(rollout_workers=2, worker_resources={"rollout": 1}, learner_resources={"learner": 1})
runtime = RayRuntime(runtime_cfg)
cfg = TrainConfig(method="at", iterations=1, episodes_per_collect=2, tools=("hammer",), base_iterations=1)
trainer = start_trainer(Run.create(cfg, sys.argv[1], progress=False), runtime, progress=False)
trainer.train()
head = ray.get_runtime_context().get_node_id()
node_id = lambda self: ray.get_runtime_context().get_node_id()
worker_nodes = {ray.get(w.__ray_call__.remote(node_id)) for w in runtime.collector.workers}
learner_node = ray.get(trainer.learner.actor.__ray_call__.remote(node_id))
placement = {"workers_on_head": head in worker_nodes, "learner_on_head": learner_node == head}
print(json.dumps({"transitions": trainer.transitions, **placement, "worker_nodes": len(worker_nodes)}))
trainer.close(); ray.shutdown(); cluster.shutdown()
"""


@pytest.mark.slow
def test_multi_node_placement_by_custom_resources(tmp_path):
    result = subprocess.run(
        [sys.executable, "-c", MULTINODE, str(tmp_path / "run")], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report == {"transitions": 50, "workers_on_head": False, "learner_on_head": True, "worker_nodes": 1}


@pytest.mark.slow
def test_ctrl_c_during_adaptation_stops_it_without_running_the_queued_jobs(ray_local, trained_run):
    """The interrupt lands when the first job reports: the job in flight is not waited for and
    the queued ones never start (a thread pool's exit would run them all first)."""
    from atla_ms.runtime import RayAdaptation

    run, trained = trained_run()
    done = []

    def interrupt_after_first(result):
        done.append((result.tool, result.seed))
        if len(done) == 1:
            os.kill(os.getpid(), signal.SIGINT)

    import ray

    cpus = ray.available_resources().get("CPU", 0)
    adaptation = RayAdaptation(run, RuntimeConfig(rollout_workers=1))
    jobs = [("crowbar", 0), ("trowel", 0), ("crowbar", 1), ("trowel", 1)]
    # Python's own Ctrl-C handler, as in an atla-ms process: a library loaded by an earlier test
    # may have put its own in place (Ray Tune leaves one that swallows the next Ctrl-C).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            adaptation.run(trained, jobs, iterations=2, episodes=1, on_done=interrupt_after_first)
    finally:
        signal.signal(signal.SIGINT, previous)
    deadline = time.monotonic() + 60  # a bound on the release, not a timing: it took over 30 s beside a training run
    while ray.available_resources().get("CPU", 0) < cpus and time.monotonic() < deadline:
        time.sleep(0.2)
    assert ray.available_resources().get("CPU", 0) == cpus, "the worker and the learner actor made in the run went"
    assert done == [("crowbar", 0)]


@pytest.mark.slow
def test_a_failed_adaptation_job_stops_the_queued_ones(ray_local, trained_run):
    from atla_ms.runtime import RayAdaptation

    run, trained = trained_run()
    done = []
    adaptation = RayAdaptation(run, RuntimeConfig(rollout_workers=1))
    jobs = [("crowbar", 0), ("no-such-tool", 0), ("trowel", 0), ("spatula", 0)]
    try:
        with pytest.raises(Exception, match="no-such-tool"):
            adaptation.run(trained, jobs, iterations=1, episodes=1, on_done=lambda r: done.append(r.tool))
    finally:
        adaptation.close()
    assert done == ["crowbar"]
