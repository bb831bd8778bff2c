"""Task benchmarks: steps/s of each tool task against ManiSkill's own PushCube-v1 run with the
same sim and control frequency and obs mode, where rgb time goes, reset costs, and what a
camera env costs to make after another was closed (the renderer kept alive, or built again).

Target (issue): our state mode at least 0.8x the PushCube-v1 baseline.
"""

from __future__ import annotations

import gc
import time

import gymnasium as gym

import atla_ms.tasks  # noqa: F401  (registers the tasks)
from atla_ms.tasks import TASKS
from atla_ms.tasks import base as task_base
from atla_ms.tasks.spec import CONTROL_FREQ, SIM_FREQ
from benchmarks.common import Figure


def _steps_per_second(env, steps: int) -> float:
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if bool(terminated) or bool(truncated):
            env.reset()
    return steps / (time.perf_counter() - start)


def _baseline(obs_mode: str, control_mode: str = "pd_joint_delta_pos"):
    return gym.make(
        "PushCube-v1",
        obs_mode=obs_mode,
        control_mode=control_mode,
        sim_config=dict(sim_freq=SIM_FREQ, control_freq=CONTROL_FREQ),
    )


def _task(task: str, obs_mode: str):
    return gym.make(f"atla_ms.tasks:{TASKS[task][0]}", obs_mode=obs_mode, tools=["hammer", "wrench"])


def bench_steps(obs_mode: str, steps: int) -> list[Figure]:
    """Against PushCube-v1 with its default joint controller, and with the same end-effector
    controller our tasks use (whose IK costs ManiSkill about 2.5 ms a step here)."""
    baselines = {"joint ctrl": _baseline(obs_mode), "EE ctrl": _baseline(obs_mode, "pd_ee_target_delta_pose")}
    rates = {k: _steps_per_second(env, steps) for k, env in baselines.items()}
    figures = []
    for task in TASKS:
        env = _task(task, obs_mode)
        rate = _steps_per_second(env, steps)
        env.close()
        for k, base in rates.items():
            figures.append(
                Figure(
                    f"{task} {obs_mode} steps/s vs PushCube-v1 ({k})",
                    rate,
                    base,
                    "steps/s",
                    target=0.8 if obs_mode == "state" else None,
                )
            )
    for env in baselines.values():
        env.close()
    return figures


def bench_rgb_breakdown(task: str = "sweep", steps: int = 10) -> list[Figure]:
    """Where one rgb step's time goes: physics substeps, each camera, and the rest (Python)."""
    env = _task(task, "rgb")
    env.reset(seed=0)
    u = env.unwrapped
    total = 1.0 / _steps_per_second(env, steps)
    start = time.perf_counter()
    for _ in range(steps):
        for _ in range(SIM_FREQ // CONTROL_FREQ):
            u.scene.step()
    physics = (time.perf_counter() - start) / steps
    cameras = {}
    for name, sensor in u._sensors.items():
        start = time.perf_counter()
        for _ in range(steps):
            u.scene.update_render()
            sensor.capture()
            sensor.get_obs(rgb=True, depth=False, segmentation=False, position=False)
        cameras[name] = (time.perf_counter() - start) / steps
    env.close()
    figures = [Figure(f"{task} rgb step: physics share", physics * 1e3, total * 1e3, "ms", higher_is_better=False)]
    figures += [
        Figure(f"{task} rgb step: camera '{name}' share", t * 1e3, total * 1e3, "ms", higher_is_better=False)
        for name, t in cameras.items()
    ]
    rest = total - physics - sum(cameras.values())
    figures.append(
        Figure(
            f"{task} rgb step: the rest (Python, obs, reward)",
            max(rest, 0.0) * 1e3,
            total * 1e3,
            "ms",
            higher_is_better=False,
        )
    )
    return figures


def bench_reset(task: str = "push", repeats: int = 10) -> list[Figure]:
    env = _task(task, "state")
    env.reset(seed=0, options={"tool": "hammer"})
    start = time.perf_counter()
    for i in range(repeats):
        env.reset(seed=i)
    same = (time.perf_counter() - start) / repeats
    start = time.perf_counter()
    for i in range(repeats):
        env.reset(seed=i, options={"tool": "wrench" if i % 2 == 0 else "hammer"})
    switch = (time.perf_counter() - start) / repeats
    env.close()
    return [
        Figure(f"{task} reset with a tool change (reconfigure)", switch * 1e3, same * 1e3, "ms", higher_is_better=False)
    ]


def _make_camera_env_seconds(task: str) -> float:
    start = time.perf_counter()
    env = _task(task, "rgb")
    seconds = time.perf_counter() - start
    env.close()
    del env
    gc.collect()
    return seconds


def bench_camera_env_after_close(task: str = "push", repeats: int = 2) -> list[Figure]:
    """A camera env made after the last one was closed (a video per tool, a test after a
    test): with the process's render system kept (the tasks' default) against the renderer
    torn down and built again (SAPIEN's behaviour without a live render system)."""
    kept, rebuilt = [], []
    keep = task_base.keep_renderer_alive
    for _ in range(repeats):
        _make_camera_env_seconds(task)  # the renderer built and kept
        kept.append(_make_camera_env_seconds(task))
        task_base.keep_renderer_alive, task_base._kept_render_system = (lambda device: None), None
        gc.collect()
        try:
            rebuilt.append(_make_camera_env_seconds(task))
        finally:
            task_base.keep_renderer_alive = keep
    return [
        Figure(
            f"{task} rgb env made after one was closed",
            1e3 * min(kept),
            1e3 * min(rebuilt),
            "ms",
            higher_is_better=False,
        )
    ]


def run(quick: bool = False) -> list[Figure]:
    steps = 100 if quick else 500
    return (
        bench_steps("state", steps)
        + bench_steps("rgb", 20 if quick else 60)
        + bench_rgb_breakdown(steps=5 if quick else 15)
        + bench_reset(repeats=4 if quick else 10)
        + bench_camera_env_after_close(repeats=1 if quick else 2)
    )
