"""Cheaper transitions: today's task path against the one it replaced, in the same run.

The replaced path is rebuilt beside the current one: the Panda's full visual meshes
(``robot_meshes="full"``), 100 Hz physics for every task (``sim_config``), ManiSkill's grasp
test at every step and ManiSkill's own end-effector controller step; in training also the
learner's per-tensor Adam and target updates, image conversion in every encoder call
with contiguous conv kernels, critic weight gradients in the actor step, and replay batches
copied episode by episode. Figures:

- rgb steps/s of push and sweep (target >= 3x);
- state steps/s of every task (targets: push >= 1.8x, the others >= 1.5x);
- collection transitions/s with a real SAC policy acting (the rollout worker's loop), state and
  rgb push;
- training transitions/s end to end in one process (collection and ATLA's updates), state
  and rgb push (targets 1.8x and 2.5x);
- the time of a checkpoint's buffer write with a full rgb meta buffer against one a tenth as
  full (target <= 1.5x), and against rewriting the whole buffer as before.

Environments are stepped in alternating blocks so that machine noise hits both paths alike.
"""

from __future__ import annotations

import shutil
import tempfile
import time
import types
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch
from mani_skill.agents.controllers.pd_ee_pose import PDEEPoseController

from atla_ms.learners import sac as sac_module
from atla_ms.learners.buffer_store import BufferStore, write_episodes
from atla_ms.learners.buffers import Episode, ReplayBuffer
from atla_ms.learners.networks import ImageEncoder
from atla_ms.tasks import TASKS
from atla_ms.tasks.episode import make_task_env
from atla_ms.tasks.spec import SIM_FREQ
from benchmarks.common import Figure

STATE_TARGETS = {"push": 1.8, "lift": 1.5, "sweep": 1.5, "hammer": 1.5}


def _replaced_path_env(task: str, obs_mode: str, tools: list[str] | None = None):
    tools = tools or ["hammer"]
    env = make_task_env(task, obs_mode, tools=tools, robot_meshes="full", sim_config=dict(sim_freq=SIM_FREQ))
    u = env.unwrapped
    u._tool_grasped = lambda: u.agent.is_grasping(u.tool)  # asked at every step, as before
    arm = u.agent.controller.controllers["arm"]
    arm.set_action = types.MethodType(PDEEPoseController.set_action, arm)  # the batched torch step
    return env


def _current_env(task: str, obs_mode: str):
    return make_task_env(task, obs_mode, tools=["hammer"])


def _interleaved_rates(envs: dict, steps: int, blocks: int = 4) -> dict[str, float]:
    """Steps/s of each env, stepped in alternating blocks of ``steps // blocks`` actions."""
    elapsed = dict.fromkeys(envs, 0.0)
    rng = np.random.default_rng(0)
    for env in envs.values():  # warm-up: the first captures build the renderer's pipelines
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
    per_block = max(1, steps // blocks)
    for _ in range(blocks):
        for name, env in envs.items():
            actions = rng.uniform(-1, 1, (per_block, *env.action_space.shape)).astype(np.float32)
            start = time.perf_counter()
            for action in actions:
                _, _, terminated, truncated, _ = env.step(action)
                if bool(terminated) or bool(truncated):
                    env.reset()
            elapsed[name] += time.perf_counter() - start
    return {name: per_block * blocks / t for name, t in elapsed.items()}


def bench_steps(task: str, obs_mode: str, steps: int, target: float | None) -> Figure:
    envs = {"current": _current_env(task, obs_mode), "replaced": _replaced_path_env(task, obs_mode)}
    try:
        rates = _interleaved_rates(envs, steps)
    finally:
        for env in envs.values():
            env.close()
    return Figure(
        f"{task} {obs_mode} steps/s vs the replaced path", rates["current"], rates["replaced"], "steps/s", target=target
    )


def bench_collection(obs_mode: str, episodes: int, target: float | None) -> Figure:
    """Transitions/s of the rollout loop (stochastic SAC actions, observations converted as a
    worker does) on push."""
    from atla_ms.learners.rollout import collect, task_shapes
    from atla_ms.learners.sac import SAC

    spec, action_dim = task_shapes("push", obs_mode)
    policy = SAC(spec, action_dim, None)
    torch.set_num_threads(1)
    envs = {"current": _current_env("push", obs_mode), "replaced": _replaced_path_env("push", obs_mode)}
    elapsed = dict.fromkeys(envs, 0.0)
    counts = dict.fromkeys(envs, 0)
    try:
        for round_ in range(episodes):
            for name, env in envs.items():
                start = time.perf_counter()
                got = collect(env, spec, policy.policy, None, None, "hammer", 1, seed=round_)
                elapsed[name] += time.perf_counter() - start
                counts[name] += sum(len(e) for e in got)
    finally:
        for env in envs.values():
            env.close()
    rate = {name: counts[name] / elapsed[name] for name in envs}
    return Figure(
        f"push {obs_mode} collection transitions/s vs replaced",
        rate["current"],
        rate["replaced"],
        "trans/s",
        target=target,
    )


def _replaced_learner(sac) -> None:
    """The learner as it was: contiguous conv kernels, per-tensor Adam (with the per-tensor
    target update and per-encoder image conversion of :func:`_replaced_learner_steps`)."""
    for module in (sac.policy, sac.target_encoder):
        module.to(memory_format=torch.contiguous_format)
    sac.reset_optimizers(fused=False)


@contextmanager
def _replaced_learner_steps(active: bool):
    """The learner's replaced steps: per-tensor target updates, each encoder converting the
    images itself from channels-last uint8 (three conversions per update, not two), and the
    actor step's backward computing the critic's weight gradients."""
    if not active:
        yield
        return

    def per_tensor(targets, sources, tau):
        with torch.no_grad():
            for t, s in zip(targets, sources):
                t.lerp_(s, tau)

    def per_encoder(self, obs):
        return torch.cat([self.convs[v](obs[v].permute(0, 3, 1, 2).float() / 255.0) for v in self.views], 1)

    @contextmanager
    def critic_gradients_too(params):
        yield

    saved = sac_module.soft_update, ImageEncoder.prepare, ImageEncoder.forward, sac_module._frozen
    saved_gather = ReplayBuffer.gather
    sac_module.soft_update, ImageEncoder.prepare, ImageEncoder.forward = per_tensor, lambda self, obs: obs, per_encoder
    sac_module._frozen, ReplayBuffer.gather = critic_gradients_too, _gather_episode_by_episode
    try:
        yield
    finally:
        sac_module.soft_update, ImageEncoder.prepare, ImageEncoder.forward, sac_module._frozen = saved
        ReplayBuffer.gather = saved_gather


def _gather_episode_by_episode(buffer: ReplayBuffer, flat: np.ndarray) -> dict:
    """The replaced batch copy: every key of every episode the batch touches, one at a time."""
    episodes, steps = buffer._locate(flat)  # the episode boundaries, cached between changes as before
    first, n = buffer.episodes[0], len(flat)
    out = {
        "obs": {k: np.empty((n, *v.shape[1:]), v.dtype) for k, v in first.obs.items()},
        "next_obs": {k: np.empty((n, *v.shape[1:]), v.dtype) for k, v in first.obs.items()},
        "actions": np.empty((n, *first.actions.shape[1:]), np.float32),
        "rewards": np.empty(n, np.float32),
        "terminated": np.empty(n, np.float32),
        "language": np.empty(n, np.int64),
    }
    for index in np.unique(episodes):
        where = np.flatnonzero(episodes == index)
        e, t = buffer.episodes[int(index)], steps[where]
        for k, frames in e.obs.items():
            out["obs"][k][where] = frames[t]
            out["next_obs"][k][where] = frames[t + 1]
        for key in ("actions", "rewards", "terminated", "language"):
            out[key][where] = getattr(e, key)[t]
    return out


def bench_training(obs_mode: str, iterations: int, target: float) -> Figure:
    """Training end to end in one process (``atla-ms train --rollout-workers 0``): ATLA on push,
    collection and learning, transitions/s over ``iterations`` meta iterations after one of
    warm-up; the replaced path swaps the trainer's env for the old one."""
    from atla_ms.learners import Run, TrainConfig, start_trainer

    tools = ["hammer", "wrench"]
    cfg = TrainConfig(
        method="atla", obs=obs_mode, iterations=iterations + 1, episodes_per_collect=2, base_iterations=2,
        tools=tools, save_buffers=False, checkpoint_every=10**6,
    )  # fmt: skip
    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in ("current", "replaced"):
            trainer = start_trainer(Run.create(cfg, Path(tmp) / path, progress=False), progress=False)
            if path == "replaced":
                trainer.collector.env.close()
                trainer.collector.env = _replaced_path_env("push", obs_mode, tools)
                _replaced_learner(trainer.learner.sac)
            try:
                with _replaced_learner_steps(path == "replaced"):
                    trainer.train(iterations=1)  # warm-up: renderer, first updates
                    start, moved = time.perf_counter(), trainer.transitions
                    trainer.train(iterations=iterations + 1)
                    rates[path] = (trainer.transitions - moved) / (time.perf_counter() - start)
            finally:
                trainer.close()
    return Figure(
        f"push {obs_mode} training transitions/s (ATLA, in-process) vs replaced",
        rates["current"],
        rates["replaced"],
        "trans/s",
        target=target,
    )


def _rgb_episode(steps: int = 50) -> Episode:
    frames = np.zeros((steps + 1, 128, 128, 3), np.uint8)
    zeros = np.zeros(steps, np.float32)
    state = np.zeros((steps + 1, 10), np.float32)
    return Episode(
        {"overhead": frames, "state": state},
        np.zeros((steps, 3), np.float32),
        zeros,
        zeros,
        zeros,
        zeros.astype(np.int64),
    )


def bench_checkpoint(capacity: int, new_per_checkpoint: int = 500, window: int = 5) -> list[Figure]:
    """Checkpoints as training makes them: ``new_per_checkpoint`` transitions (one 128x128 rgb
    view) added between two, from an empty meta buffer until it has been full for ``window``
    checkpoints. The median time of the ``window`` checkpoints around a tenth full against
    the last ``window`` (full); and the last against rewriting the whole buffer, as every
    checkpoint did before."""
    episode = _rgb_episode()
    per_checkpoint = max(1, new_per_checkpoint // len(episode))
    folder = Path(tempfile.mkdtemp(prefix="atla-bench-buffer-"))
    try:
        store, buffer = BufferStore(folder / "buffer"), ReplayBuffer(capacity)
        fills, times, manifest = [], [], None
        while len(times) < window or fills[-window] < capacity - len(episode):
            for _ in range(per_checkpoint):
                buffer.add(episode)
            start = time.perf_counter()
            manifest = store.save(buffer, manifest)  # as a checkpoint does: from the last one's manifest
            store.commit(manifest)
            times.append(time.perf_counter() - start)
            fills.append(len(buffer))
        tenth = int(np.argmin(np.abs(np.array(fills) - capacity / 10)))
        around_tenth = times[max(0, tenth - window // 2) : tenth + window // 2 + 1]
        start = time.perf_counter()
        write_episodes(folder / "whole.npz", list(buffer.episodes))
        whole = time.perf_counter() - start
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    full, small = float(np.median(times[-window:])), float(np.median(around_tenth))
    return [
        Figure(
            f"checkpoint buffer write, full vs 1/10 ({capacity} rgb)",
            full,
            small,
            "s",
            higher_is_better=False,
            target=1.5,
        ),
        Figure("checkpoint buffer write, full: incremental vs whole", full, whole, "s", higher_is_better=False),
    ]


def run(quick: bool = False) -> Iterator[Figure]:
    """Each figure as soon as it is measured (the runner prints it then: a late failure, such
    as a full disk in the checkpoint figures, keeps the earlier ones)."""
    for task in ("push", "sweep"):
        yield bench_steps(task, "rgb", 20 if quick else 80, 3.0)
    for task in TASKS:
        yield bench_steps(task, "state", 100 if quick else 600, STATE_TARGETS[task])
    yield bench_collection("state", 4 if quick else 16, None)
    yield bench_collection("rgb", 2 if quick else 6, None)
    yield bench_training("state", 2 if quick else 6, 1.8)
    yield bench_training("rgb", 1 if quick else 3, 2.5)
    yield from bench_checkpoint(3_000 if quick else 30_000)
