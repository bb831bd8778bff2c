"""The Panda used by the tool tasks: ManiSkill's Panda with a Cartesian target-delta controller.

The tasks command end-effector velocities at 5 Hz, i.e. per-step deltas of up to 4 cm and
pi/20 rad, which ManiSkill's stock ``pd_ee_target_delta_pose`` (normalised to 0.1 rad) cannot
express. This agent adds ``pd_ee_target_delta_pose_raw``: the same controller taking raw deltas
(metres, radians) with a wider rotation bound, and a stronger gripper for the 2 kg tools of the
sweeping and hammering tasks (the original environments used stronger fingers too).
"""

from __future__ import annotations

from copy import deepcopy
from dataclasses import dataclass, fields

import numpy as np
import sapien
import torch
from mani_skill.agents.controllers.pd_ee_pose import PDEEPoseController, PDEEPoseControllerConfig
from mani_skill.agents.registration import register_agent
from mani_skill.agents.robots.panda.panda import Panda
from mani_skill.utils.structs import Pose
from transforms3d.euler import euler2quat
from transforms3d.quaternions import qmult

from atla_ms.tasks.robot_meshes import low_poly_panda_urdf

CONTROL_MODE = "pd_ee_target_delta_pose_raw"
ROOT_FRAME = "root_translation:root_aligned_body_rotation"
#: The fingertips reach this far below the TCP (the pads' centre); measured on the Panda model.
FINGERTIP_BELOW_TCP = 0.0095


def next_target(previous: np.ndarray, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The target after ``delta`` (dx, dy, dz, then rotation as intrinsic X-Y-Z Euler angles,
    ManiSkill's "XYZ") from ``previous`` (position, quaternion wxyz), in the root frame: the
    translation added, the rotation composed on the left, the real part kept non-negative."""
    position = (previous[:3] + delta[:3]).astype(np.float32)
    rotation = qmult(euler2quat(*delta[3:6], axes="rxyz"), previous[3:]).astype(np.float32)
    return position, -rotation if rotation[0] < 0 else rotation


class OneEnvTargetDeltaPoseController(PDEEPoseController):
    """ManiSkill's target-delta end-effector controller, with the step for one CPU env done
    in numpy: the same target pose (translation and rotation in the root frame, composed onto
    the last target) and the same pinocchio IK call, without the batched torch pose algebra
    around it, which cost about 0.9 of the 1.1 ms the stock ``set_action`` takes here. A
    batched or GPU scene, or another frame, takes the stock path. Tests check both paths give
    the same states."""

    one_env_steps = 0
    """How many steps took the numpy path (tests check that it is the one used)."""

    def set_action(self, action):
        c = self.config
        if (
            self.scene.gpu_sim_enabled
            or self.scene.num_envs != 1
            or c.frame != ROOT_FRAME
            or not (c.use_target and c.use_delta)
        ):
            return super().set_action(action)
        self.one_env_steps += 1
        action = self._preprocess_action(action)
        self._step = 0
        self._start_qpos = self.qpos
        position, rotation = next_target(self._target_pose.raw_pose[0].cpu().numpy(), action[0].cpu().numpy())
        self._target_pose = Pose.create_from_pq(
            torch.from_numpy(position)[None], torch.from_numpy(rotation)[None], device=self.device
        )
        kinematics = self.kinematics
        q0 = self.articulation.get_qpos()[0, kinematics.pmodel_active_joint_indices].cpu().numpy()
        result, success, _ = kinematics.pmodel.compute_inverse_kinematics(
            kinematics.end_link_idx,
            sapien.Pose(position, rotation),
            initial_qpos=q0,
            active_qmask=kinematics.qmask,
            max_iterations=100,
        )
        if success:
            target = torch.from_numpy(result[kinematics.pmodel_controlled_joint_indices].astype(np.float32))[None]
            self._target_qpos = target.to(self.device)
        else:
            self._target_qpos = self._start_qpos
        if self.config.interpolate:
            self._step_size = (self._target_qpos - self._start_qpos) / self._sim_steps
        else:
            self.set_drive_targets(self._target_qpos)


@dataclass
class OneEnvTargetDeltaPoseControllerConfig(PDEEPoseControllerConfig):
    controller_cls = OneEnvTargetDeltaPoseController


@register_agent()
class ToolPanda(Panda):
    uid = "atla_tool_panda"
    gripper_force_limit = 200

    @property
    def _controller_configs(self):
        configs = super()._controller_configs
        stock = configs["pd_ee_target_delta_pose"]["arm"]
        arm = OneEnvTargetDeltaPoseControllerConfig(**{f.name: deepcopy(getattr(stock, f.name)) for f in fields(stock)})
        arm.pos_lower, arm.pos_upper = -0.1, 0.1
        arm.rot_lower, arm.rot_upper = -0.5, 0.5
        arm.normalize_action = False
        configs[CONTROL_MODE] = dict(arm=arm, gripper=deepcopy(configs["pd_ee_target_delta_pose"]["gripper"]))
        return configs


class LowPolyToolPanda(ToolPanda):
    """The same robot (same uid, joints, collision meshes and controllers, so states transfer
    between the two) drawn with decimated visual meshes for cheap camera observations; see
    :mod:`atla_ms.tasks.robot_meshes`. Not registered: the task builds it when asked for
    ``robot_meshes="low"``."""

    @property
    def urdf_path(self) -> str:
        return str(low_poly_panda_urdf())
