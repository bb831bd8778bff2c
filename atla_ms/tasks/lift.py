"""ToolLift-v1: grasp the tool and lift its centre of mass to 10 cm above the table."""

from __future__ import annotations

import math

import torch
from mani_skill.utils.registration import register_env

from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.spec import TaskSpec

TARGET_HEIGHT = 0.10

LIFT = TaskSpec(
    horizon=25,
    axes=("vx", "vy", "vz", "yaw"),
    low=(-0.1, -0.1, -0.1, -math.pi / 4),
    high=(0.1, 0.1, 0.1, math.pi / 4),
    tool_mass=0.2,
    ee_start={"x": (0.48, 0.52), "y": (-0.02, 0.02), "z": (0.30, 0.30), "yaw": (-math.pi / 3, math.pi / 3)},
    tool_spawn={"x": (0.46, 0.54), "y": (-0.04, 0.04), "yaw": (-math.pi, math.pi)},
    reward_weights={"ee_tool": 0.1, "tool_target": 0.5},
    views=("overhead", "wrist"),
    workspace={"y": (-0.5, 0.5), "z": (-1.0, 0.6)},
)


@register_env("ToolLift-v1", max_episode_steps=LIFT.horizon)
class ToolLiftEnv(ToolTaskEnv):
    """
    **Task Description:**
    The Panda reaches down to a tool lying on the table, grasps it and lifts it until the
    tool's centre of mass is 10 cm above the table. Actions are hand velocities vx, vy, vz in
    [-0.1, 0.1] m/s and a yaw rate in [-pi/4, pi/4] rad/s; the policy never commands the
    gripper: it closes when the fingertips go below 1 cm and re-opens above 5 cm if nothing
    is held (the paper's heuristic). 25 steps at 5 Hz. Reward (paper):
    0.1 max(0, 1 - d(EE, tool) / d0) + 0.5 max(0, 1 - d(tool CoM, 10 cm height) / d0').

    **Randomizations:**
    - the hand starts 30 cm above the table at x in [0.48, 0.52] m, y in [-0.02, 0.02] m with
      a yaw in [-pi/3, pi/3]
    - the tool rests below it at x in [0.46, 0.54] m, y in [-0.04, 0.04] m, yaw uniform in
      [-pi, pi]

    **Success Conditions:**
    - the tool's centre of mass is within 10% of its start distance from the 10 cm target
      height (about +-0.9 cm: lifted too high fails too); success does not end the episode,
      the hand leaving |y| <= 0.5 m or z <= 0.6 m does (fail)
    """

    task_spec = LIFT

    def _initialize_task(self, env_idx: torch.Tensor):
        self._place_tool(env_idx)

    def evaluate(self) -> dict:
        tool = self.tool.pose.p
        info = self._normalize(
            {
                "ee_tool": torch.linalg.norm(self.agent.tcp.pose.p - tool, dim=1),
                "tool_target": (TARGET_HEIGHT - tool[:, 2]).abs(),
            }
        )
        info["success"] = self._closed_enough(info, "tool_target")
        return info

    def compute_dense_reward(self, obs, action, info) -> torch.Tensor:
        # 0.1 max(0, 1 - d(EE, tool) / d0) + 0.5 max(0, 1 - d(tool CoM, target height) / d0)
        return self._weighted_reward(info)

    def _get_obs_extra(self, info: dict) -> dict:
        obs = self._hand_obs()
        if self.obs_mode_struct.use_state:  # privileged poses; the tool's shape is never observed
            obs.update(tool_pose=self.tool.pose.raw_pose)
        return obs
