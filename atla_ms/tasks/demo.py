"""Roll out one episode of a tool task with a scripted or random policy and record it.

Frames come from the task's 512x512 render camera; the video is written with imageio, the
last frame also as a PNG, so that a user can look at what happened.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.tasks import TASKS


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


def make_env(task: str, tool: str, obs_mode: str = "state", render: bool = False, tools=None):
    import gymnasium as gym

    if task not in TASKS:
        from atla_ms.learners.methods import ConfigError

        raise ConfigError(f"unknown task {task!r}: choose one of {', '.join(TASKS)}")
    env_id, _ = TASKS[task]
    kwargs = dict(obs_mode=obs_mode, tools=tools or [tool], tool=tool)
    if render:
        kwargs["render_mode"] = "rgb_array"
    return gym.make(f"atla_ms.tasks:{env_id}", **kwargs)


def run_episode(
    task: str,
    tool: str,
    policy: str = "scripted",
    seed: int = 0,
    video: Path | None = None,
    image: Path | None = None,
    progress: bool = True,
) -> EpisodeResult:
    """One episode; ``video``/``image`` paths switch recording on."""
    from tqdm import tqdm

    from atla_ms.tasks.scripted import scripted_policy

    if policy not in ("scripted", "random"):
        from atla_ms.learners.methods import ConfigError

        raise ConfigError(f"unknown policy {policy!r}: use 'scripted' or 'random'")
    record = video is not None or image is not None
    env = make_env(task, tool, render=record)
    try:
        unwrapped = env.unwrapped
        spec = unwrapped.task_spec
        env.reset(seed=seed)
        env.action_space.seed(seed)
        actor = scripted_policy(task, unwrapped) if policy == "scripted" else None
        if actor is not None:
            actor.reset()
        frames = [_frame(env)] if record else []
        total, normalized, info = 0.0, [], {}
        for _ in tqdm(
            range(spec.horizon), desc=f"{task}/{tool}/{policy}", unit="step", disable=not progress, leave=False
        ):
            action = actor.act() if actor is not None else env.action_space.sample()
            _, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            normalized.append(float(unwrapped.compute_normalized_dense_reward(None, None, info)[0]))
            if record:
                frames.append(_frame(env))
            if bool(terminated) or bool(truncated):
                break
        if video is not None:
            _write_video(frames, Path(video))
        if image is not None:
            _write_image(frames[-1], Path(image))
        return EpisodeResult(
            task,
            tool,
            policy,
            len(normalized),
            total,
            float(np.sum(normalized) / spec.horizon),
            normalized[-1],
            bool(info["success"][0]),
            video,
            image,
        )
    finally:
        env.close()


def _frame(env) -> np.ndarray:
    frame = env.render()
    frame = frame.cpu().numpy() if hasattr(frame, "cpu") else np.asarray(frame)
    return frame[0] if frame.ndim == 4 else frame


def _write_video(frames: list[np.ndarray], path: Path, fps: int = 5) -> None:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial{path.suffix}")
    with imageio.get_writer(tmp, fps=fps, macro_block_size=16) as writer:
        for frame in frames:
            writer.append_data(frame)
    tmp.replace(path)


def _write_image(frame: np.ndarray, path: Path) -> None:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial{path.suffix}")
    imageio.imwrite(tmp, frame)
    tmp.replace(path)


def evaluate_scripted(task: str, tools: list[str], seeds: int = 1, progress: bool = True) -> list[EpisodeResult]:
    """The scripted policy on each tool and seed: which tools it handles, and how well."""
    from tqdm import tqdm

    jobs = [(tool, seed) for tool in tools for seed in range(seeds)]
    return [
        run_episode(task, tool, seed=seed, progress=False)
        for tool, seed in tqdm(jobs, desc=f"scripted {task}", unit="episode", disable=not progress)
    ]
