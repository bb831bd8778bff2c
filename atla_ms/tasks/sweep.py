"""ToolSweep-v1: hold the tool and sweep a heavy cylinder across the table to y = -0.40 m."""

from __future__ import annotations

import math

import sapien
import torch
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Pose
from transforms3d.euler import euler2quat

from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.spec import TaskSpec, world

CYLINDER_RADIUS, CYLINDER_HEIGHT, CYLINDER_MASS = 0.03, 0.15, 5.0
CYLINDER_START = (0.50, 0.0)
TARGET_Y = -0.40

SWEEP = TaskSpec(
    horizon=40,
    axes=("vx", "vy", "vz", "yaw"),
    low=(-0.2, -0.2, -0.2, -math.pi / 4),
    high=(0.2, 0.2, 0.2, math.pi / 4),
    tool_mass=2.0,
    ee_start={"x": (0.45, 0.55), "y": (0.10, 0.20), "z": (0.30, 0.30), "yaw": (-math.pi / 2, math.pi / 2)},
    tool_spawn={"x": (0.45, 0.55), "y": (0.10, 0.20), "yaw": (-math.pi, math.pi)},
    reward_weights={"ee_tool": 0.1, "tool_cylinder": 0.1, "cylinder_target": 0.5},
    views=("overhead", "side"),
    workspace={"y": (-0.5, 0.5), "z": (-1.0, 0.6)},
    extra={"side_view": ((0.4, 0.6, 0.2), (0.5, -0.15, 0.03))},
)


@register_env("ToolSweep-v1", max_episode_steps=SWEEP.horizon)
class ToolSweepEnv(ToolTaskEnv):
    """
    **Task Description:**
    The Panda grasps a 2 kg tool and uses it to sweep a 5 kg upright cylinder (radius 3 cm,
    height 15 cm), which starts at (0.50, 0) m, towards the line y = -0.40 m. Actions are hand
    velocities vx, vy, vz in [-0.2, 0.2] m/s and a yaw rate in [-pi/4, pi/4] rad/s; the
    gripper follows the paper's height heuristic. 40 steps at 5 Hz. Reward (paper):
    0.1 max(0, 1 - d(EE, tool)/d0) + 0.1 max(0, 1 - d(tool, cylinder)/d0)
    + 0.5 max(0, 1 - d(cylinder, target line)/d0). The cylinder's friction is 0.3 (a choice:
    heavy but slidable, so the sweep is feasible for the arm's force limits).

    **Randomizations:**
    - the hand starts 30 cm above the table at x in [0.45, 0.55] m, y in [0.10, 0.20] m,
      yaw in [-pi/2, pi/2]
    - the tool rests at x in [0.45, 0.55] m, y in [0.10, 0.20] m, yaw in [-pi, pi], moved
      further in +y if needed so that its footprint keeps 3 cm from the cylinder

    **Success Conditions:**
    - the cylinder has covered 90% of its way to y = -0.40 m (success does not end the
      episode); the hand leaving |y| <= 0.5 m or z <= 0.6 m does (fail)
    """

    task_spec = SWEEP

    def _load_task_objects(self):
        builder = self.scene.create_actor_builder()
        material = sapien.physx.PhysxMaterial(static_friction=0.3, dynamic_friction=0.3, restitution=0.0)
        # SAPIEN cylinders run along x: turn them upright.
        upright = sapien.Pose(q=euler2quat(0, math.pi / 2, 0))
        builder.add_cylinder_collision(
            upright, radius=CYLINDER_RADIUS, half_length=CYLINDER_HEIGHT / 2, material=material
        )
        builder.add_cylinder_visual(
            upright,
            radius=CYLINDER_RADIUS,
            half_length=CYLINDER_HEIGHT / 2,
            material=sapien.render.RenderMaterial(base_color=[0.1, 0.35, 0.85, 1.0]),
        )
        builder.set_mass_and_inertia(
            CYLINDER_MASS, sapien.Pose(), _cylinder_inertia(CYLINDER_MASS, CYLINDER_RADIUS, CYLINDER_HEIGHT)
        )
        builder.set_initial_pose(sapien.Pose(p=world(*CYLINDER_START, CYLINDER_HEIGHT / 2)))
        self.cylinder = builder.build(name="cylinder")

    def _initialize_task(self, env_idx: torch.Tensor):
        b = len(env_idx)
        self.cylinder.set_pose(
            Pose.create_from_pq(torch.tensor(world(*CYLINDER_START, CYLINDER_HEIGHT / 2)).repeat(b, 1))
        )
        self.cylinder.set_linear_velocity(torch.zeros(b, 3))
        self.cylinder.set_angular_velocity(torch.zeros(b, 3))
        self._place_tool(env_idx, keep_out=("y", CYLINDER_START[1] + CYLINDER_RADIUS + 0.03))

    def evaluate(self) -> dict:
        tool, cylinder = self.tool.pose.p, self.cylinder.pose.p
        info = self._normalize(
            {
                "ee_tool": torch.linalg.norm(self.agent.tcp.pose.p - tool, dim=1),
                "tool_cylinder": torch.linalg.norm(tool[:, :2] - cylinder[:, :2], dim=1),
                "cylinder_target": (cylinder[:, 1] - TARGET_Y).abs(),
            }
        )
        info["success"] = self._closed_enough(info, "cylinder_target")
        return info

    def compute_dense_reward(self, obs, action, info) -> torch.Tensor:
        # 0.1 max(0, 1 - d(EE, tool)/d0) + 0.1 max(0, 1 - d(tool, cylinder)/d0)
        # + 0.5 max(0, 1 - d(cylinder, target line)/d0)
        return self._weighted_reward(info)

    def _get_obs_extra(self, info: dict) -> dict:
        obs = self._hand_obs()
        if self.obs_mode_struct.use_state:  # privileged poses; the tool's shape is never observed
            obs.update(tool_pose=self.tool.pose.raw_pose, cylinder_pose=self.cylinder.pose.raw_pose)
        return obs


def _cylinder_inertia(mass: float, radius: float, height: float) -> list[float]:
    """Principal inertia of a solid cylinder standing on its axis (z)."""
    side = mass * (3 * radius**2 + height**2) / 12
    return [side, side, mass * radius**2 / 2]
