"""Does a policy see the same scene with the low-poly robot? Renders each task's cameras in the
same simulator states with the full and the low-poly Panda and measures, per view, the mean
absolute pixel difference (MAD, in 0-255 levels) and the structural similarity (SSIM).

As a yardstick, the same figures are computed between two consecutive control steps of one
episode with the full meshes: the smallest change of scene a policy has to notice. The
low-poly robot should change the picture far less than one step does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.tasks.demo import write_image
from atla_ms.tasks.episode import make_task_env
from atla_ms.tasks.scripted import scripted_policy

#: The checked bounds (docs/tasks.md shows the measured figures: at most 1.2 levels and at
#: least 0.96 SSIM): every view and pose within them, with room for other Mesa versions, and,
#: where one control step visibly changes a view (by ``VISIBLE_STEP`` levels or more), the
#: low-poly difference below a third of that change.
MAX_MAD = 2.0
MIN_SSIM = 0.95
MAX_SHARE_OF_ONE_STEP = 1 / 3
VISIBLE_STEP = 1.0


def ssim(a: np.ndarray, b: np.ndarray, sigma: float = 1.5) -> float:
    """Structural similarity of two HxWxC uint8 images (Wang et al. 2004, Gaussian window,
    averaged over channels and pixels)."""
    from scipy.ndimage import gaussian_filter

    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    values = []
    for channel in range(a.shape[2]):
        x, y = a[..., channel].astype(np.float64), b[..., channel].astype(np.float64)
        mx, my = gaussian_filter(x, sigma), gaussian_filter(y, sigma)
        vx = gaussian_filter(x * x, sigma) - mx * mx
        vy = gaussian_filter(y * y, sigma) - my * my
        cov = gaussian_filter(x * y, sigma) - mx * my
        index = ((2 * mx * my + c1) * (2 * cov + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
        values.append(index.mean())
    return float(np.mean(values))


def mad(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


@dataclass(frozen=True)
class ViewDifference:
    task: str
    view: str
    pose: int
    mad: float
    """Low-poly against full meshes, same state."""
    ssim: float
    step_mad: float
    """Full meshes, this state against the one a control step earlier."""
    step_ssim: float


def _views(env) -> dict[str, np.ndarray]:
    obs = env.unwrapped.get_obs()
    return {name: data["rgb"][0].cpu().numpy() for name, data in obs["sensor_data"].items()}


def compare_robot_meshes(
    task: str, poses: int = 3, tool: str = "hammer", seed: int = 0, picture: Path | None = None
) -> list[ViewDifference]:
    """Pose k: a reset and ``4 + 6 k`` steps of the task's scripted policy with the full robot
    (so the hand is at work near the tool, as in training), the same state set in the low-poly
    env, both rendered. ``picture`` writes full | low-poly | difference (x4) of the first
    pose's views as a PNG."""
    full = make_task_env(task, "rgb", tools=[tool], robot_meshes="full")
    low = make_task_env(task, "rgb", tools=[tool], robot_meshes="low")
    results, rows = [], []
    try:
        for pose in range(poses):
            full.reset(seed=seed + pose)
            low.reset(seed=seed + pose)
            policy = scripted_policy(task, full.unwrapped)
            policy.reset()
            for _ in range(4 + 6 * pose):
                full.step(policy.act())
            before = _views(full)
            full.step(policy.act())
            low.unwrapped.set_state_dict(full.unwrapped.get_state_dict())
            seen, low_seen = _views(full), _views(low)
            for view, image in seen.items():
                results.append(
                    ViewDifference(
                        task,
                        view,
                        pose,
                        mad(image, low_seen[view]),
                        ssim(image, low_seen[view]),
                        mad(image, before[view]),
                        ssim(image, before[view]),
                    )
                )
                if pose == 0:
                    diff = np.clip(np.abs(image.astype(np.int16) - low_seen[view]) * 4, 0, 255).astype(np.uint8)
                    rows.append(np.concatenate([image, low_seen[view], diff], 1))
    finally:
        full.close()
        low.close()
    if picture is not None:
        write_image(np.concatenate(rows, 0), Path(picture))
    return results


def within_bounds(d: ViewDifference) -> bool:
    small_beside_a_step = d.step_mad < VISIBLE_STEP or d.mad <= MAX_SHARE_OF_ONE_STEP * d.step_mad
    return d.mad <= MAX_MAD and d.ssim >= MIN_SSIM and small_beside_a_step
