"""Collecting episodes from a tool task: the loop both the in-process driver and the Ray
rollout workers run. Observations become numpy frames (float32 state or uint8 images), each
episode is conditioned on one description drawn from the tool's rows of the embedding table.
"""

from __future__ import annotations

import gc
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from atla_ms.learners.buffers import Episode
from atla_ms.learners.networks import ObsSpec

ActFn = Callable[[dict[str, np.ndarray], int], np.ndarray]


def make_task_env(task: str, obs_mode: str, tools: list[str] | None = None):
    from atla_ms.learners.methods import ConfigError
    from atla_ms.tasks import TASKS

    if task not in TASKS:
        raise ConfigError(f"unknown task {task!r}: choose one of {', '.join(TASKS)}")
    if obs_mode not in ("state", "rgb"):
        raise ConfigError(f"unknown observation mode {obs_mode!r}: use 'state' or 'rgb'")
    return gym.make(f"atla_ms.tasks:{TASKS[task][0]}", obs_mode=obs_mode, tools=tools)


_heap_frozen = False


def make_collection_env(task: str, obs_mode: str, tools: list[str] | None = None):
    """:func:`make_task_env` for a process that collects episodes.

    Every tool change builds a new scene, and ManiSkill then runs a full ``gc.collect()``. In
    a process that holds torch, ManiSkill and a policy, that pass scans about 300k objects:
    150 ms here, a third of a 25-step episode. So the first call builds a throw-away env
    (which pulls in ManiSkill's lazy imports and caches) and freezes the long-lived heap out
    of the cyclic collector (``gc.freeze``); later passes scan only the scene being replaced
    (about 1 ms). Memory stays flat over many tool changes (measured: 90 changes, no growth).
    """
    global _heap_frozen
    if not _heap_frozen:
        make_task_env(task, obs_mode, tools[:1] if tools else None).close()
        gc.collect()
        gc.freeze()
        _heap_frozen = True
    return make_task_env(task, obs_mode, tools)


def obs_spec_of(env, obs_mode: str) -> ObsSpec:
    unwrapped = env.unwrapped
    if obs_mode == "state":
        return ObsSpec("state", state_dim=int(env.observation_space.shape[-1]))
    return ObsSpec("rgb", views=tuple(unwrapped.task_spec.views), image_size=128)


def obs_arrays(obs, spec: ObsSpec) -> dict[str, np.ndarray]:
    """One step's observation as numpy frames (the batch dimension of ManiSkill dropped)."""
    if spec.kind == "state":
        return {"state": obs[0].cpu().numpy().astype(np.float32)}
    return {v: obs["sensor_data"][v]["rgb"][0].cpu().numpy() for v in spec.views}


def collect(
    env, spec: ObsSpec, act: ActFn, tool: str, episodes: int, language_rows: np.ndarray | None, rng: np.random.Generator
) -> list[Episode]:
    """``episodes`` full episodes with ``tool``; each draws one description row (or -1)."""
    out = []
    for _ in range(episodes):
        obs, info = env.reset(seed=int(rng.integers(2**31 - 1)), options={"tool": tool})
        language = int(rng.choice(language_rows)) if language_rows is not None and len(language_rows) else -1
        frames = [obs_arrays(obs, spec)]
        actions, rewards, terminated, truncated = [], [], [], []
        success = False
        while True:
            action = np.asarray(act(frames[-1], language), np.float32)
            obs, reward, term, trunc, info = env.step(action)
            frames.append(obs_arrays(obs, spec))
            actions.append(action)
            rewards.append(float(reward))
            terminated.append(bool(term))
            truncated.append(bool(trunc))
            success = success or bool(info["success"][0])
            if terminated[-1] or truncated[-1]:
                break
        out.append(
            Episode(
                obs={k: np.stack([f[k] for f in frames]) for k in frames[0]},
                actions=np.stack(actions),
                rewards=np.array(rewards, np.float32),
                terminated=np.array(terminated, bool),
                truncated=np.array(truncated, bool),
                language=np.full(len(actions), language, np.int64),
                tool=tool,
                info={"success": success},
            )
        )
    return out
