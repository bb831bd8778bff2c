"""ToolHammer-v1: hold the tool and drive a stiff nail further into a hole in a block."""

from __future__ import annotations

import math

import sapien
import torch
from mani_skill.utils.registration import register_env
from transforms3d.euler import euler2quat

from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.spec import TaskSpec, world

# Geometry (original frame, metres). The hole runs along -y into the block's +y face.
BLOCK_X, BLOCK_Y = (0.45, 0.55), (-0.22, -0.10)
HOLE_Z, HOLE_HALF = 0.06, 0.012
HOLE_END_Y = -0.164
SHAFT_RADIUS, SHAFT_LENGTH = 0.01, 0.07
HEAD_RADIUS, HEAD_THICKNESS = 0.02, 0.006
NAIL_TIP_START_Y = -0.145  # 4.5 cm inside the block
NAIL_TRAVEL = 0.02
NAIL_FRICTION = 19.0
"""Joint friction of the nail's slide (N): what the original needed to push it in."""

HAMMER = TaskSpec(
    horizon=40,
    axes=("vx", "vy", "vz", "yaw"),
    low=(-0.2, -0.2, -0.2, -math.pi / 4),
    high=(0.2, 0.2, 0.2, math.pi / 4),
    tool_mass=2.0,
    ee_start={"x": (0.45, 0.55), "y": (0.15, 0.20), "z": (0.30, 0.35), "yaw": (-math.pi / 2, math.pi / 2)},
    tool_spawn={"x": (0.44, 0.56), "y": (0.10, 0.20), "yaw": (-math.pi, math.pi)},
    reward_weights={"ee_tool": 0.1, "tool_nail": 0.1, "nail_hole": 0.5},
    views=("overhead", "side"),
    workspace={"y": (-0.5, 0.5), "z": (-1.0, 0.6)},
    extra={"side_view": ((0.1, 0.4, 0.2), (0.5, -0.08, 0.06))},
)


@register_env("ToolHammer-v1", max_episode_steps=HAMMER.horizon)
class ToolHammerEnv(ToolTaskEnv):
    """
    **Task Description:**
    A nail sticks 2.5 cm out of a square-section blind hole (axis along y, 6 cm above the table) in the +y
    face of a fixed block at x = 0.5 m. The Panda grasps a 2 kg tool and strikes the nail's
    head in -y to drive it the remaining 2 cm to the hole's end. Actions are hand velocities
    vx, vy, vz in [-0.2, 0.2] m/s and a yaw rate in [-pi/4, pi/4] rad/s; the gripper follows
    the paper's height heuristic. 40 steps at 5 Hz. Reward (paper):
    0.1 max(0, 1 - d(EE, tool)/d0) + 0.1 max(0, 1 - d(tool, nail head)/d0)
    + 0.5 max(0, 1 - d(nail tip, hole end)/d0).

    The nail slides on a prismatic joint with 19 N of joint friction (a choice: the original
    needed about 19 N to push the nail, which contact friction in a loose hole cannot give
    reproducibly), so a gentle push does not move it and a strike does.

    **Randomizations:**
    - the hand starts at x in [0.45, 0.55] m, y in [0.15, 0.20] m, z in [0.30, 0.35] m,
      yaw in [-pi/2, pi/2]
    - the tool rests at x in [0.44, 0.56] m, y in [0.10, 0.20] m, yaw in [-pi, pi], moved
      further in +y if needed to keep 3 cm from the nail head

    **Success Conditions:**
    - the nail has been driven 90% of its remaining travel (success does not end the
      episode); the hand leaving |y| <= 0.5 m or z <= 0.6 m does (fail)
    """

    task_spec = HAMMER

    def _load_task_objects(self):
        self.block = self._build_block()
        self.nail = self._build_nail()

    def _build_block(self):
        builder = self.scene.create_actor_builder()
        wood = sapien.render.RenderMaterial(base_color=[0.62, 0.45, 0.3, 1.0])
        (x0, x1), (y0, y1), h = BLOCK_X, BLOCK_Y, 0.12
        xc = (x0 + x1) / 2
        # A block with a square-section blind hole: back part plus four walls around the hole.
        boxes = [
            ((x0, x1), (y0, HOLE_END_Y), (0.0, h)),
            ((x0, x1), (HOLE_END_Y, y1), (0.0, HOLE_Z - HOLE_HALF)),
            ((x0, x1), (HOLE_END_Y, y1), (HOLE_Z + HOLE_HALF, h)),
            ((x0, xc - HOLE_HALF), (HOLE_END_Y, y1), (HOLE_Z - HOLE_HALF, HOLE_Z + HOLE_HALF)),
            ((xc + HOLE_HALF, x1), (HOLE_END_Y, y1), (HOLE_Z - HOLE_HALF, HOLE_Z + HOLE_HALF)),
        ]
        for (ax, bx), (ay, by), (az, bz) in boxes:
            pose = sapien.Pose(p=world((ax + bx) / 2, (ay + by) / 2, (az + bz) / 2))
            half = [(bx - ax) / 2, (by - ay) / 2, (bz - az) / 2]
            builder.add_box_collision(pose, half)
            builder.add_box_visual(pose, half, material=wood)
        builder.set_initial_pose(sapien.Pose())
        return builder.build_static(name="block")

    def _build_nail(self):
        builder = self.scene.create_articulation_builder()
        xc = sum(BLOCK_X) / 2
        base = builder.create_link_builder()
        base.set_name("nail_base")
        nail = builder.create_link_builder(base)
        nail.set_name("nail")
        steel = sapien.render.RenderMaterial(base_color=[0.75, 0.75, 0.78, 1.0], metallic=0.8, roughness=0.3)
        # Link frame: origin at the nail's tip, +x pointing out of the hole (+y in the world).
        along = sapien.Pose(q=euler2quat(0, 0, math.pi / 2))
        shaft = sapien.Pose(p=[SHAFT_LENGTH / 2, 0, 0])
        head = sapien.Pose(p=[SHAFT_LENGTH + HEAD_THICKNESS / 2, 0, 0])
        nail.add_cylinder_collision(shaft, radius=SHAFT_RADIUS, half_length=SHAFT_LENGTH / 2)
        nail.add_cylinder_visual(shaft, radius=SHAFT_RADIUS, half_length=SHAFT_LENGTH / 2, material=steel)
        nail.add_cylinder_collision(head, radius=HEAD_RADIUS, half_length=HEAD_THICKNESS / 2)
        nail.add_cylinder_visual(head, radius=HEAD_RADIUS, half_length=HEAD_THICKNESS / 2, material=steel)
        # The slide axis is the joint's x: pointing into the hole (-y), travel [0, 2 cm].
        into = sapien.Pose(p=world(xc, NAIL_TIP_START_Y, HOLE_Z), q=[0.0, 0.0, 0.0, 1.0]) * along
        nail.set_joint_properties(
            "prismatic",
            limits=[[0.0, NAIL_TRAVEL]],
            pose_in_parent=into,
            pose_in_child=sapien.Pose(q=[0.0, 0.0, 0.0, 1.0]),
            friction=NAIL_FRICTION,
            damping=5.0,
        )
        nail.set_joint_name("nail_slide")
        builder.set_initial_pose(sapien.Pose())
        return builder.build(name="nail", fix_root_link=True)

    def _initialize_task(self, env_idx: torch.Tensor):
        b = len(env_idx)
        self.nail.set_qpos(torch.zeros(b, 1))
        self.nail.set_qvel(torch.zeros(b, 1))
        head_y = NAIL_TIP_START_Y + SHAFT_LENGTH + HEAD_THICKNESS
        self._place_tool(env_idx, keep_out=("y", head_y + 0.03))

    def _nail_tip(self) -> torch.Tensor:
        return self.nail.links_map["nail"].pose.p

    def evaluate(self) -> dict:
        tip = self._nail_tip()
        head = tip + torch.tensor([0.0, SHAFT_LENGTH + HEAD_THICKNESS, 0.0], device=self.device)
        tool = self.tool.pose.p
        info = self._normalize(
            {
                "ee_tool": torch.linalg.norm(self.agent.tcp.pose.p - tool, dim=1),
                "tool_nail": torch.linalg.norm(tool - head, dim=1),
                "nail_hole": (tip[:, 1] - HOLE_END_Y).abs(),
            }
        )
        info["success"] = self._closed_enough(info, "nail_hole")
        return info

    def compute_dense_reward(self, obs, action, info) -> torch.Tensor:
        # 0.1 max(0, 1 - d(EE, tool)/d0) + 0.1 max(0, 1 - d(tool, nail head)/d0)
        # + 0.5 max(0, 1 - d(nail tip, hole end)/d0)
        return self._weighted_reward(info)

    def _get_obs_extra(self, info: dict) -> dict:
        obs = self._hand_obs()
        if self.obs_mode_struct.use_state:  # privileged poses; the tool's shape is never observed
            obs.update(tool_pose=self.tool.pose.raw_pose, nail_tip_pos=self._nail_tip(), nail_qpos=self.nail.get_qpos())
        return obs
