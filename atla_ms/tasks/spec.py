"""What defines a tool task: its constants (:class:`TaskSpec`, in the frame of the authors'
original environments, whose robot base was at the origin), the frame change to ManiSkill's
table scene (:func:`world`), the paper's reward term and the tool's footprint on the table."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import torch
from mani_skill.utils.geometry.rotation_conversions import axis_angle_to_quaternion

from atla_ms.tools import Tool

ROBOT_BASE_X = -0.615
CONTROL_FREQ = 5
SIM_FREQ = 100


def world(x: float, y: float, z: float) -> list[float]:
    """A position of the original environments (robot base at the origin) in ManiSkill's frame."""
    return [x + ROBOT_BASE_X, y, z]


@dataclass(frozen=True)
class TaskSpec:
    """The constants of one task (from the paper and the authors' original environments, see
    docs/tasks.md), in the original frame."""

    horizon: int
    axes: tuple[str, ...]
    """Action dimensions, in order: a subset of vx, vy, vz, yaw."""
    low: tuple[float, ...]
    high: tuple[float, ...]
    """Velocity ranges (m/s, rad/s) the normalised action [-1, 1] maps onto."""
    tool_mass: float
    ee_start: dict[str, tuple[float, float]]
    """Ranges of the end-effector start: x, y, z (m) and yaw (rad)."""
    tool_spawn: dict[str, tuple[float, float]]
    """Ranges of the tool's start: x, y (m) and yaw (rad)."""
    reward_weights: dict[str, float]
    """Weight of each ``max(0, 1 - d / d0)`` term of the reward, keyed by distance name."""
    views: tuple[str, ...]
    workspace: dict[str, tuple[float, float]]
    """End-effector bounds; leaving them ends the episode (``fail``), as in the original."""
    gripper: str = "auto"
    """``closed``: held closed (push); ``auto``: the paper's height heuristic."""
    close_below: float = 0.01
    """The gripper closes once the fingertips are lower than this (m above the table)."""
    open_above: float = 0.05
    """... and re-opens above this when it holds nothing."""
    max_tool_size: float = 0.42
    success_fraction: float = 0.9
    """Success once the main distance has closed by this fraction of its start value."""
    sim_freq: int = SIM_FREQ
    """PhysX steps per second. Pushing runs at 50 (its scripted-policy results unchanged within
    noise, docs/tasks.md); the grasping tasks keep 100, where halving it changed theirs."""
    extra: dict = field(default_factory=dict)

    @property
    def max_reward(self) -> float:
        return float(sum(self.reward_weights.values()))

    def in_world(self) -> TaskSpec:
        """This spec with its x ranges (hand start, tool spawn, workspace) in ManiSkill's frame."""

        def shifted(ranges: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
            return {
                k: (lo + ROBOT_BASE_X, hi + ROBOT_BASE_X) if k == "x" else (lo, hi) for k, (lo, hi) in ranges.items()
            }

        return replace(
            self,
            ee_start=shifted(self.ee_start),
            tool_spawn=shifted(self.tool_spawn),
            workspace=shifted(self.workspace),
        )


def closeness(normalized_distance: torch.Tensor) -> torch.Tensor:
    """A reward term of the paper: ``max(0, 1 - d / d0)``."""
    return (1.0 - normalized_distance).clamp_min(0.0)


def yaw_quaternion(yaw: torch.Tensor) -> torch.Tensor:
    """Quaternions (wxyz) of rotations by ``yaw`` about world z."""
    return axis_angle_to_quaternion(torch.stack([torch.zeros_like(yaw), torch.zeros_like(yaw), yaw], -1))


def tool_footprint(tool: Tool, points: int = 48) -> np.ndarray:
    """The tool's convex footprint on the table (xy, relative to its CoM), ``points`` vertices."""
    from scipy.spatial import ConvexHull

    xy = np.vstack([part[:, :2] for part in tool.collision_parts])
    hull = xy[ConvexHull(xy).vertices]
    idx = np.linspace(0, len(hull), points, endpoint=False).astype(int)
    return hull[idx].astype(np.float32)
