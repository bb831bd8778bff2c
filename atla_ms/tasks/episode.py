"""The one place that makes a task env and the one episode loop: training collection,
adaptation, scripted demos and policy videos all step an env through :func:`run_episode`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from atla_ms.errors import ConfigError
from atla_ms.tasks import TASKS

OBS_MODES = ("state", "rgb")


def make_task_env(
    task: str,
    obs_mode: str = "state",
    tools: list[str] | None = None,
    render: bool = False,
    sim_freq: int | None = None,
    **kwargs,
):
    """``gym.make`` of a tool task by its short name (push, lift, sweep, hammer); ``render``
    adds the 512x512 render camera for videos, and draws the robot with its full meshes
    unless ``robot_meshes`` says otherwise; ``sim_freq`` overrides the task's physics rate
    (a run's recorded one)."""
    if task not in TASKS:
        raise ConfigError(f"unknown task {task!r}: choose one of {', '.join(TASKS)}")
    if obs_mode not in OBS_MODES:
        raise ConfigError(f"unknown observation mode {obs_mode!r}: use {' or '.join(map(repr, OBS_MODES))}")
    if sim_freq is not None:
        kwargs["sim_config"] = {**kwargs.get("sim_config", {}), "sim_freq": sim_freq}
    if render:
        kwargs["render_mode"] = "rgb_array"
        kwargs.setdefault("robot_meshes", "full")
    return gym.make(f"atla_ms.tasks:{TASKS[task][0]}", obs_mode=obs_mode, tools=tools, **kwargs)


def render_frame(env) -> np.ndarray:
    """The render camera's picture as one HxWx3 uint8 array."""
    frame = env.render()
    frame = frame.cpu().numpy() if hasattr(frame, "cpu") else np.asarray(frame)
    return frame[0] if frame.ndim == 4 else frame


@dataclass
class EpisodeSteps:
    """What one episode gave, step by step (the first observation is the reset's)."""

    observations: list[Any] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    terminated: list[bool] = field(default_factory=list)
    truncated: list[bool] = field(default_factory=list)
    infos: list[dict] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    """Render-camera pictures (with ``record``): the reset's, then one per step."""

    @property
    def episode_return(self) -> float:
        return float(sum(self.rewards))

    @property
    def succeeded_at_some_step(self) -> bool:
        return any(bool(info["success"][0]) for info in self.infos)

    @property
    def succeeded_at_end(self) -> bool:
        return bool(self.infos[-1]["success"][0])


def run_episode(
    env,
    act: Callable[[Any], np.ndarray],
    seed: int,
    options: dict | None = None,
    observe: Callable[[Any], Any] = lambda obs: obs,
    record: bool = False,
    on_reset: Callable[[], None] | None = None,
) -> EpisodeSteps:
    """Reset with ``seed`` (and ``options``, e.g. the tool), call ``on_reset`` (a scripted
    policy reads the new scene), then step ``act(observe(obs))`` until the episode
    terminates or is truncated."""
    obs, _ = env.reset(seed=seed, options=options)
    if on_reset is not None:
        on_reset()
    steps = EpisodeSteps(observations=[observe(obs)])
    if record:
        steps.frames.append(render_frame(env))
    while True:
        action = np.asarray(act(steps.observations[-1]), np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        steps.observations.append(observe(obs))
        steps.actions.append(action)
        steps.rewards.append(float(reward))
        steps.terminated.append(bool(terminated))
        steps.truncated.append(bool(truncated))
        steps.infos.append(info)
        if record:
            steps.frames.append(render_frame(env))
        if steps.terminated[-1] or steps.truncated[-1]:
            return steps
