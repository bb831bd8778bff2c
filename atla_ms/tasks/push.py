"""ToolPush-v1: push the tool so that its centre of mass reaches a target on the table."""

from __future__ import annotations

import math

import torch
from mani_skill.utils.building import actors
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Pose
from transforms3d.euler import euler2quat

from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.spec import TaskSpec, closeness, world

TARGET_XY = (0.75, 0.15)
HAND_START = (0.38, 0.0)

PUSH = TaskSpec(
    horizon=25,
    axes=("vx", "vy", "yaw"),
    low=(-0.05, -0.1, -math.pi / 4),
    high=(0.15, 0.1, math.pi / 4),
    tool_mass=0.2,
    ee_start={
        "x": (HAND_START[0], HAND_START[0]),
        "y": (HAND_START[1], HAND_START[1]),
        "z": (0.012, 0.012),
        "yaw": (0.0, 0.0),
    },
    tool_spawn={"x": (0.50, 0.58), "y": (-0.06, 0.06), "yaw": (-math.pi, math.pi)},
    reward_weights={"tool_target": 1.0},
    views=("overhead",),
    workspace={"x": (0.2, 0.8), "y": (-0.3, 0.3)},
    gripper="closed",
    success_fraction=0.8,
    sim_freq=50,
)


@register_env("ToolPush-v1", max_episode_steps=PUSH.horizon)
class ToolPushEnv(ToolTaskEnv):
    """
    **Task Description:**
    The Panda, its gripper held closed with the fingertips just above the table, pushes a
    tool lying on the table so that the tool's centre of mass reaches a fixed target at
    (0.75, 0.15) m from the robot base. Actions are planar velocities of the hand:
    vx in [-0.05, 0.15] m/s, vy in [-0.1, 0.1] m/s and a yaw rate in [-pi/4, pi/4] rad/s
    (the hand's height is fixed). 25 steps at 5 Hz. Reward (paper): max(0, 1 - d(tool CoM,
    target) / d0), d0 the distance at the start of the episode.

    **Randomizations:**
    - the tool's position: x in [0.50, 0.58] m, y in [-0.06, 0.06] m from the robot base,
      pushed further out when needed so that it never starts under the hand (at x = 0.38 m)
    - the tool's yaw: uniform in [-pi, pi]; it rests in its stable pose
    - the hand always starts at (0.38, 0) m, its TCP 12 mm above the table (fingertips 2.5 mm) (fixed, as in
      the original environment)

    **Success Conditions:**
    - the tool's centre of mass is within 20% of its initial distance of the target (success
      does not end the episode); leaving x in [0.2, 0.8] m or y in [-0.3, 0.3] m does (fail)
    """

    task_spec = PUSH

    def _load_task_objects(self):
        self.target = actors.build_red_white_target(
            self.scene,
            radius=0.04,
            thickness=1e-4,
            name="target",
            add_collision=False,
            body_type="kinematic",
            initial_pose=Pose.create_from_pq(world(*TARGET_XY, 1e-3)),
        )

    def _initialize_task(self, env_idx: torch.Tensor):
        hand_x = world(*HAND_START, 0.0)[0]
        self._place_tool(env_idx, keep_out=("x", hand_x + 0.04))
        b = len(env_idx)
        p = torch.tensor(world(*TARGET_XY, 1e-3)).repeat(b, 1)
        q = torch.tensor(euler2quat(0, math.pi / 2, 0), dtype=torch.float32).repeat(b, 1)  # the disc lies flat
        self.target.set_pose(Pose.create_from_pq(p, q))

    def evaluate(self) -> dict:
        tool_target = torch.linalg.norm(self.tool.pose.p[:, :2] - self.target.pose.p[:, :2], dim=1)
        info = self._normalize({"tool_target": tool_target})
        info["success"] = self._closed_enough(info, "tool_target")
        return info

    def compute_dense_reward(self, obs, action, info) -> torch.Tensor:
        return closeness(info["norm_dist_tool_target"])  # max(0, 1 - d(tool CoM, target) / d0)

    def _get_obs_extra(self, info: dict) -> dict:
        obs = self._hand_obs()
        if self.obs_mode_struct.use_state:  # privileged poses; the tool's shape is never observed
            obs.update(tool_pose=self.tool.pose.raw_pose, target_pos=self.target.pose.p)
        return obs
