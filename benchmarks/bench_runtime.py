"""Runtime benchmarks: collection throughput of a distributed run (state obs) with 1 and 2
rollout workers against the raw single-process env loop of the same run, broadcast cost per
weight version against one base update, learner idle fraction, object-store use over a run,
the end-to-end gain of overlapping collection with learning (multi-task baseline), and
adaptation to test tools on Ray workers against in-process adaptation.

Target (issue): per-worker efficiency >= 0.85 of the raw rate, with learning running.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from atla_ms.learners import Run, TrainConfig, start_trainer
from atla_ms.learners.rollout import make_collection_env
from atla_ms.tasks.episode import make_task_env
from benchmarks.common import Figure

TOOLS = ["hammer", "wrench"]


def raw_rate(steps: int = 300) -> float:
    env = make_task_env("push", "state", TOOLS)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        if bool(term) or bool(trunc):
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def tool_change(resets: int = 10) -> list[Figure]:
    """A reset that changes the tool, with the long-lived heap frozen out of the garbage
    collector (what rollout processes do) against the same reset without."""
    import gc

    env = make_task_env("push", "state", TOOLS)
    env.reset(seed=0, options={"tool": TOOLS[0]})

    def mean_reset_ms() -> float:
        start = time.perf_counter()
        for i in range(resets):
            env.reset(seed=i, options={"tool": TOOLS[(i + 1) % 2]})
        return (time.perf_counter() - start) / resets * 1e3

    plain = mean_reset_ms()
    gc.collect()
    gc.freeze()
    try:
        frozen = mean_reset_ms()
    finally:
        gc.unfreeze()
        env.close()
    return [Figure("reset with a tool change: heap frozen vs not", frozen, plain, "ms", higher_is_better=False)]


def _store_used() -> float:
    import ray

    total = ray.cluster_resources().get("object_store_memory", 0.0)
    return total - ray.available_resources().get("object_store_memory", total)


def distributed(workers: int, iterations: int, base: float) -> list[Figure]:
    from atla_ms.runtime import RayRuntime, RuntimeConfig

    runtime = RayRuntime(RuntimeConfig(rollout_workers=workers, num_cpus=2, object_store_mb=256))
    cfg = TrainConfig(
        method="sac",
        iterations=iterations,
        episodes_per_collect=2 * workers,
        tools=TOOLS,
        base_iterations=2,
        save_buffers=False,
        checkpoint_every=10**6,
    )
    with tempfile.TemporaryDirectory() as tmp:
        trainer = start_trainer(Run.create(cfg, Path(tmp) / "run", progress=False), runtime, progress=False)
        trainer.train(iterations=1)  # warm up: workers built, weights fetched
        used_early = _store_used()
        t0, transitions0 = time.perf_counter(), trainer.transitions
        collect_s = update_s = 0.0
        while trainer.iteration < iterations:
            start = time.perf_counter()
            episodes = trainer.receive(trainer.submit(TOOLS[trainer.iteration % 2]))
            collect_s += time.perf_counter() - start
            start = time.perf_counter()
            trainer.learner.add_and_update(episodes)
            update_s += time.perf_counter() - start
            trainer.iteration += 1
        wall = time.perf_counter() - t0
        moved = trainer.transitions - transitions0
        used_late = _store_used()
        import ray

        learner = trainer.learner
        start = time.perf_counter()
        for _ in range(5):  # one publish (ray.put in the learner) and one fetch, per version
            learner._published = None
            _, ref = learner.published()
            ray.get(ref[0])
        broadcast = (time.perf_counter() - start) / 5
        one_update = update_s / max(1, iterations - 1)
        trainer.close()
    ray.shutdown()
    per_worker = moved / collect_s / workers
    return [
        Figure(
            f"{workers} worker(s): collection transitions/s per worker vs raw env loop",
            per_worker,
            base,
            "trans/s",
            target=0.85,
        ),
        Figure(
            f"{workers} worker(s): end-to-end transitions/s (learning included) vs raw", moved / wall, base, "trans/s"
        ),
        Figure(
            f"{workers} worker(s): broadcast per weight version vs one update round",
            broadcast * 1e3,
            one_update * 1e3,
            "ms",
            higher_is_better=False,
        ),
        Figure(
            f"{workers} worker(s): learner idle fraction (wall time not updating)",
            1 - update_s / wall,
            1.0,
            "fraction",
            higher_is_better=False,
        ),
        Figure(
            f"{workers} worker(s): object store in use, late vs early in the run",
            max(used_late, 1.0),
            max(used_early, 1.0),
            "bytes",
            higher_is_better=False,
        ),
    ]


def _training_rate(workers: int, iterations: int, overlap: bool) -> float:
    """Transitions/s of a whole multi-task run after its first iteration (warm-up)."""
    from atla_ms.runtime import RayRuntime, RuntimeConfig

    runtime = RayRuntime(RuntimeConfig(rollout_workers=workers, num_cpus=2, object_store_mb=256))
    cfg = TrainConfig(
        method="sac",
        iterations=iterations,
        episodes_per_collect=workers,
        tools=TOOLS,
        base_iterations=5,
        save_buffers=False,
        checkpoint_every=10**6,
        overlap_collection=overlap,
    )
    with tempfile.TemporaryDirectory() as tmp:
        trainer = start_trainer(Run.create(cfg, Path(tmp) / "run", progress=False), runtime, progress=False)
        trainer.train(iterations=1)
        start, transitions = time.perf_counter(), trainer.transitions
        trainer.train()
        rate = (trainer.transitions - transitions) / (time.perf_counter() - start)
        trainer.close()
    import ray

    ray.shutdown()
    return rate


def overlap(workers: int, iterations: int) -> list[Figure]:
    sequential = _training_rate(workers, iterations, overlap=False)
    overlapped = _training_rate(workers, iterations, overlap=True)
    return [
        Figure(
            f"{workers} worker(s): sac run transitions/s, overlapped vs sequential", overlapped, sequential, "trans/s"
        )
    ]


def adaptation(workers: int, tools: list[str], iterations: int) -> list[Figure]:
    """Adaptation jobs per second: on ``workers`` Ray workers (one job each at a time) vs in-process."""
    from atla_ms.learners.local_adaptation import adapt
    from atla_ms.runtime import RayAdaptation, RuntimeConfig, ray_session

    cfg = TrainConfig(
        method="atla",
        iterations=1,
        episodes_per_collect=2,
        tools=TOOLS,
        descriptions_per_tool=8,
        base_iterations=1,
        save_buffers=False,
    )
    with tempfile.TemporaryDirectory() as tmp:
        trainer = start_trainer(Run.create(cfg, Path(tmp) / "run", progress=False), progress=False)
        trainer.train()
        run, state = trainer.run, trainer.run.trained_sac_state()
        env = make_collection_env(cfg.task, cfg.obs, tools[:1])
        start = time.perf_counter()
        for tool in tools:
            adapt(run, state, tool, env, iterations=iterations)
        local = len(tools) / (time.perf_counter() - start)
        env.close()
        config = RuntimeConfig(rollout_workers=workers, num_cpus=2, object_store_mb=256)
        with ray_session(config):
            ray_adaptation = RayAdaptation(run, config)
            ray_adaptation.run(
                state, [(tools[0], 0)] * workers, iterations=1
            )  # warm up: every worker and its learner actor started
            start = time.perf_counter()
            ray_adaptation.run(state, [(t, 0) for t in tools], iterations=iterations)
            remote = len(tools) / (time.perf_counter() - start)
            ray_adaptation.close()
        trainer.close()
    return [Figure(f"{workers} worker(s): adaptation jobs/s on Ray vs in-process", remote, local, "jobs/s")]


def run(quick: bool = False) -> list[Figure]:
    base = raw_rate(150 if quick else 400)
    iterations = 4 if quick else 12
    figures = tool_change(4 if quick else 10) + distributed(1, iterations, base) + distributed(2, iterations, base)
    figures += overlap(1, 3 if quick else 6) + overlap(2, 3 if quick else 6)
    tools = ["crowbar", "trowel"] if quick else ["crowbar", "trowel", "spoon", "plier"]
    return figures + adaptation(1, tools, 2 if quick else 4) + adaptation(2, tools, 2 if quick else 4)
