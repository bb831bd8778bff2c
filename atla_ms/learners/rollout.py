"""Collecting episodes from a tool task: what both the in-process driver and the Ray rollout
workers run. Observations become numpy frames (float32 state or uint8 images), each episode
is conditioned on one description drawn from the tool's rows of the embedding table.

A collection request is (tool, episodes, seed): everything random in it (resets,
descriptions, action noise) comes from the seed, so any process that serves it returns the
same episodes. An evaluation request is (tool, starts): deterministic episodes from given
start states and description draws, whose returns are reported and whose transitions are not
kept.
"""

from __future__ import annotations

import gc
from dataclasses import dataclass
from functools import cache

import numpy as np
import torch

from atla_ms.learners.buffers import Episode
from atla_ms.learners.networks import ObsSpec, Policy
from atla_ms.learners.sac import policy_action
from atla_ms.tasks.episode import make_task_env, run_episode


def draw_seed(rng: np.random.Generator) -> int:
    """A seed for one request or reset, drawn from a run's generator."""
    return int(rng.integers(2**31 - 1))


_heap_frozen = False


def make_collection_env(task: str, obs_mode: str, tools: list[str] | None = None, sim_freq: int | None = None):
    """:func:`~atla_ms.tasks.episode.make_task_env` for a process that collects episodes.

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
    return make_task_env(task, obs_mode, tools, sim_freq=sim_freq)


@cache
def task_shapes(task: str, obs_mode: str) -> tuple[ObsSpec, int]:
    """What a task's policy observes and how many action dimensions it has, read from a
    short-lived state env (0.9 s; an rgb env would start the renderer). Image sizes come from
    the task's camera configs."""
    env = make_task_env(task, "state")
    try:
        action_dim = int(env.action_space.shape[-1])
        if obs_mode == "state":
            return ObsSpec("state", state_dim=int(env.observation_space.shape[-1])), action_dim
        cameras = env.unwrapped._sensor_configs
        views = tuple(env.unwrapped.task_spec.views)
        sizes = {(cameras[v].width, cameras[v].height) for v in views}
        if len(sizes) != 1 or len({*next(iter(sizes))}) != 1:
            raise ValueError(f"the {task} task's views must share one square image size, not {sorted(sizes)}")
        return ObsSpec("rgb", views=views, image_size=next(iter(sizes))[0]), action_dim
    finally:
        env.close()


def obs_arrays(obs, spec: ObsSpec) -> dict[str, np.ndarray]:
    """One step's observation as numpy frames (the batch dimension of ManiSkill dropped)."""
    if spec.kind == "state":
        return {"state": obs[0].cpu().numpy().astype(np.float32)}
    return {v: obs["sensor_data"][v]["rgb"][0].cpu().numpy() for v in spec.views}


def _policy_episode(
    env,
    spec: ObsSpec,
    policy: Policy,
    embeddings: torch.Tensor | None,
    language: int,
    tool: str,
    reset_seed: int,
    deterministic: bool = False,
    generator: torch.Generator | None = None,
):
    """One episode of ``policy`` with ``tool`` and description row ``language``, observed as numpy frames."""
    return run_episode(
        env,
        lambda frame: policy_action(policy, embeddings, frame, language, deterministic, generator),
        reset_seed,
        options={"tool": tool},
        observe=lambda obs: obs_arrays(obs, spec),
    )


def collect(
    env,
    spec: ObsSpec,
    policy: Policy,
    embeddings: torch.Tensor | None,
    language_rows: np.ndarray | None,
    tool: str,
    episodes: int,
    seed: int,
) -> list[Episode]:
    """One collection request: ``episodes`` full episodes of ``policy`` (stochastic) with
    ``tool``; each draws one description row of ``language_rows`` (or -1 without language)."""
    generator = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        reset_seed = draw_seed(rng)
        language = int(rng.choice(language_rows)) if language_rows is not None and len(language_rows) else -1
        steps = _policy_episode(env, spec, policy, embeddings, language, tool, reset_seed, generator=generator)
        frames = steps.observations
        out.append(
            Episode(
                obs={k: np.stack([f[k] for f in frames]) for k in frames[0]},
                actions=np.stack(steps.actions),
                rewards=np.array(steps.rewards, np.float32),
                terminated=np.array(steps.terminated, bool),
                truncated=np.array(steps.truncated, bool),
                language=np.full(len(steps.actions), language, np.int64),
                tool=tool,
                info={"success": steps.succeeded_at_some_step},
            )
        )
    return out


def description_row(language_rows: np.ndarray | None, draw: int) -> int:
    """The description row an evaluation start's ``draw`` picks from a tool's rows (-1 without language)."""
    return int(language_rows[draw % len(language_rows)]) if language_rows is not None and len(language_rows) else -1


def evaluate_policy(
    env,
    spec: ObsSpec,
    policy: Policy,
    embeddings: torch.Tensor | None,
    language_rows: np.ndarray | None,
    tool: str,
    starts: list[tuple[int, int]],
) -> list[tuple[float, bool]]:
    """Deterministic episodes (the policy's mean action) with ``tool``, one per start: a
    (reset seed, description draw) pair, the draw picking the description row
    ``language_rows[draw % len(language_rows)]``. Returns (return, success) per episode;
    nothing is kept for learning."""
    results = []
    for reset_seed, draw in starts:
        language = description_row(language_rows, draw)
        steps = _policy_episode(env, spec, policy, embeddings, language, tool, reset_seed, deterministic=True)
        results.append((steps.episode_return, steps.succeeded_at_some_step))
    return results


class LocalCollector:
    """Collects in this process with a learner's live policy. :meth:`close` closes its env
    (the trainer's case); :func:`~atla_ms.learners.local_adaptation.adapt` leaves the caller's env
    to the caller."""

    def __init__(self, env, spec: ObsSpec, policy: Policy, embeddings: torch.Tensor | None, table):
        self.env, self.spec, self.policy, self.embeddings, self.table = env, spec, policy, embeddings, table

    def collect(self, tool: str, episodes: int, seed: int) -> list[Episode]:
        rows = None if self.table is None else self.table.rows(tool)
        return collect(self.env, self.spec, self.policy, self.embeddings, rows, tool, episodes, seed)

    def evaluate(self, tool: str, starts: list[tuple[int, int]]) -> list[tuple[float, bool]]:
        rows = None if self.table is None else self.table.rows(tool)
        return evaluate_policy(self.env, self.spec, self.policy, self.embeddings, rows, tool, starts)

    def submit(self, tool: str, episodes: int, seed: int) -> Collected:
        """Collects now, with the weights of now: what a remote collector submitted now returns."""
        return Collected(self.collect(tool, episodes, seed))

    def close(self) -> None:
        self.env.close()


@dataclass
class Collected:
    """A collection already made (the in-process counterpart of a pending Ray collection)."""

    episodes: list[Episode]

    def result(self) -> list[Episode]:
        return self.episodes
