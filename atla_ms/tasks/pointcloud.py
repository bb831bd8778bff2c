"""A picture of what the ``pointcloud`` observation gives: every camera's points of one reset
scene, fused in the world frame and coloured as the cameras saw them, from above and from the
side (docs/tasks.md shows one per task)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from atla_ms.atomic import atomic_file
from atla_ms.tasks import TASKS

WORK_AREA = ((-0.7, 0.35), 0.55)
"""x range and half y range (world frame, m) drawn: the robot's reach; the table runs further."""


def scene_points(task: str, tool: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(xyz, rgb) of the points the task's cameras see after a reset, the empty background
    (w = 0) and the ground below the table top left out."""
    env = gym.make(TASKS[task][0], obs_mode="pointcloud", tools=[tool])
    try:
        obs, _ = env.reset(seed=seed)
        cloud = obs["pointcloud"]
        xyzw, rgb = cloud["xyzw"][0].cpu().numpy(), cloud["rgb"][0].cpu().numpy()
    finally:
        env.close()
    x, y, z = xyzw[:, 0], xyzw[:, 1], xyzw[:, 2]
    work_area = (x > WORK_AREA[0][0]) & (x < WORK_AREA[0][1]) & (np.abs(y) < WORK_AREA[1]) & (z > -0.005) & (z < 0.6)
    keep = (xyzw[:, 3] > 0) & work_area
    return xyzw[keep, :3], rgb[keep]


def plot_pointcloud(task: str, tool: str, out: Path, seed: int = 0) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xyz, rgb = scene_points(task, tool, seed)
    views = TASKS[task][1].views
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), dpi=100)
    for ax, (i, j, names) in zip(axes, ((0, 1, ("x (m)", "y (m)")), (0, 2, ("x (m)", "z (m)")))):
        order = np.argsort(xyz[:, 3 - i - j]) if j == 1 else np.argsort(-xyz[:, 1])  # nearest points drawn last
        ax.scatter(xyz[order, i], xyz[order, j], c=rgb[order] / 255.0, s=1.5, linewidths=0)
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.set_aspect("equal")
        ax.set_title(("from above", "from the side (y)")[j - 1], fontsize=9)
    fig.suptitle(f"{task} with the {tool}: pointcloud of {' + '.join(views)} ({len(xyz)} points)", fontsize=10)
    fig.tight_layout()
    with atomic_file(Path(out)) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight")
    plt.close(fig)
    return Path(out)
