"""The Panda used by the tool tasks: ManiSkill's Panda with a Cartesian target-delta controller.

The tasks command end-effector velocities at 5 Hz, i.e. per-step deltas of up to 4 cm and
pi/20 rad, which ManiSkill's stock ``pd_ee_target_delta_pose`` (normalised to 0.1 rad) cannot
express. This agent adds ``pd_ee_target_delta_pose_raw``: the same controller taking raw deltas
(metres, radians) with a wider rotation bound, and a stronger gripper for the 2 kg tools of the
sweeping and hammering tasks (the original environments used stronger fingers too).
"""

from __future__ import annotations

from copy import deepcopy

from mani_skill.agents.registration import register_agent
from mani_skill.agents.robots.panda.panda import Panda

from atla_ms.tasks.robot_meshes import low_poly_panda_urdf

CONTROL_MODE = "pd_ee_target_delta_pose_raw"
#: The fingertips reach this far below the TCP (the pads' centre); measured on the Panda model.
FINGERTIP_BELOW_TCP = 0.0095


@register_agent()
class ToolPanda(Panda):
    uid = "atla_tool_panda"
    gripper_force_limit = 200

    @property
    def _controller_configs(self):
        configs = super()._controller_configs
        arm = deepcopy(configs["pd_ee_target_delta_pose"]["arm"])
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
