"""Roll out one episode of a tool task with a scripted or random policy and record it.

Frames come from the task's 512x512 render camera; the video is written with imageio, the
last frame also as a PNG, so that a user can look at what happened.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from tqdm import tqdm

from atla_ms.atomic import atomic_file
from atla_ms.errors import ConfigError
from atla_ms.tasks.episode import make_task_env, run_episode
from atla_ms.tasks.scripted import scripted_policy


@dataclass
class EpisodeResult:
    task: str
    tool: str
    policy: str
    steps: int
    episode_return: float
    normalized_return: float
    """Mean normalised reward per step (the return divided by horizon x maximum reward)."""
    final_normalized_reward: float
    success: bool
    video: Path | None
    image: Path | None


def demo_episode(
    task: str,
    tool: str,
    policy: str = "scripted",
    seed: int = 0,
    video: Path | None = None,
    image: Path | None = None,
) -> EpisodeResult:
    """One episode; ``video``/``image`` paths switch recording on."""
    if policy not in ("scripted", "random"):
        raise ConfigError(f"unknown policy {policy!r}: use 'scripted' or 'random'")
    record = video is not None or image is not None
    env = make_task_env(task, tools=[tool], tool=tool, render=record)
    try:
        unwrapped = env.unwrapped
        spec = unwrapped.task_spec
        env.action_space.seed(seed)
        actor = scripted_policy(task, unwrapped) if policy == "scripted" else None
        steps = run_episode(
            env,
            (lambda _: actor.act()) if actor is not None else (lambda _: env.action_space.sample()),
            seed,
            record=record,
            on_reset=actor.reset if actor is not None else None,
        )
        normalized = [float(unwrapped.compute_normalized_dense_reward(None, None, info)[0]) for info in steps.infos]
        if video is not None:
            write_video(steps.frames, Path(video))
        if image is not None:
            write_image(steps.frames[-1], Path(image))
        return EpisodeResult(
            task,
            tool,
            policy,
            len(normalized),
            steps.episode_return,
            float(np.sum(normalized) / spec.horizon),
            normalized[-1],
            steps.succeeded_at_end,
            video,
            image,
        )
    finally:
        env.close()


def write_video(frames: list[np.ndarray], path: Path, fps: int = 5) -> None:
    with atomic_file(path) as tmp, imageio.get_writer(tmp, fps=fps, macro_block_size=16) as writer:
        for frame in frames:
            writer.append_data(frame)


def write_image(frame: np.ndarray, path: Path) -> None:
    with atomic_file(path) as tmp:
        imageio.imwrite(tmp, frame)


def evaluate_scripted(task: str, tools: list[str], seeds: int = 1, progress: bool = True) -> list[EpisodeResult]:
    """The scripted policy on each tool and seed: which tools it handles, and how well."""
    jobs = [(tool, seed) for tool in tools for seed in range(seeds)]
    return [
        demo_episode(task, tool, seed=seed)
        for tool, seed in tqdm(jobs, desc=f"scripted {task}", unit="episode", disable=not progress)
    ]


def write_scripted_csv(path: Path, results: list[EpisodeResult]) -> Path:
    """The per-episode figures of :func:`evaluate_scripted` as CSV."""
    with atomic_file(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["task", "tool", "normalized_return", "final_normalized_reward", "success"])
        for r in results:
            writer.writerow(
                [r.task, r.tool, f"{r.normalized_return:.4f}", f"{r.final_normalized_reward:.4f}", int(r.success)]
            )
    return Path(path)
