"""Scripted, privileged policies: proof that each task is solvable with these dynamics, and a
source of demonstrations.

They read the simulator state (tool pose, the tool's mesh, the task objects) that a learned
policy never sees, and command the same normalised velocity actions a policy would. They are
written for one environment (``num_envs == 1``), the CPU backend's case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from atla_ms.tasks.agent import FINGERTIP_BELOW_TCP
from atla_ms.tasks.base import ToolTaskEnv
from atla_ms.tasks.hammer import HEAD_THICKNESS, SHAFT_LENGTH
from atla_ms.tasks.lift import TARGET_HEIGHT as LIFT_TARGET_HEIGHT
from atla_ms.tasks.spec import CONTROL_FREQ, tool_footprint
from atla_ms.tasks.sweep import CYLINDER_RADIUS, TARGET_Y
from atla_ms.tools import Tool

GRIPPER_OPENING = 0.075


@dataclass(frozen=True)
class Grasp:
    """Where to grasp a tool, in the tool's frame (origin at its centre of mass)."""

    x: float
    y: float
    z: float
    width: float


def find_grasp(tool: Tool, max_width: float = GRIPPER_OPENING - 0.01, prefer_x: float = 0.0) -> Grasp | None:
    """The slice across the tool's long axis nearest ``prefer_x`` that fits between the fingers."""
    mesh = trimesh.load(str(tool.visual_path), force="mesh", process=False)
    best = None
    lo, hi = mesh.bounds[:, 0]
    for x in np.arange(lo + 0.01, hi - 0.01, 0.005):
        section = mesh.section(plane_origin=[x, 0, 0], plane_normal=[1, 0, 0])
        if section is None:
            continue
        pts = section.vertices
        width = float(np.ptp(pts[:, 1]))
        if width > max_width:
            continue
        candidate = Grasp(float(x), float(pts[:, 1].mean()), float((pts[:, 2].min() + pts[:, 2].max()) / 2), width)
        if best is None or abs(x - prefer_x) < abs(best.x - prefer_x):
            best = candidate
    return best


def _yaw_of(q: np.ndarray) -> float:
    """Yaw of a body's x axis (wxyz quaternion)."""
    w, x, y, z = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _wrap_half_turn(angle: float) -> float:
    """An angle wrapped to [-pi/2, pi/2): the gripper is symmetric under a half turn."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


class ScriptedPolicy:
    """Base: turns desired hand motions into the task's normalised action."""

    def __init__(self, env: ToolTaskEnv):
        self.env = env
        self.spec = env.task_spec
        self.low = np.array(self.spec.low)
        self.high = np.array(self.spec.high)

    def reset(self) -> None:
        self.phase = 0
        self.steps_in_phase = 0

    # state read-outs
    def tcp(self) -> np.ndarray:
        return self.env.agent.tcp.pose.p[0].cpu().numpy().astype(np.float64)

    def hand_yaw(self) -> float:
        # The TCP is turned half a turn about x (fingers down), so its x axis gives the yaw.
        return _yaw_of(self.env.agent.tcp.pose.q[0].cpu().numpy())

    def controller_target(self) -> tuple[np.ndarray, float]:
        """Where the end-effector controller is driving the hand (it leads the actual pose).

        Deltas are added to this target, not to the measured pose: steering from the measured
        pose would add the lag again every step and oscillate.
        """
        target = self.env.agent.controller.controllers["arm"]._target_pose
        base = self.env.agent.robot.pose.p[0].cpu().numpy()
        return target.p[0].cpu().numpy().astype(np.float64) + base, _yaw_of(target.q[0].cpu().numpy())

    def tool_pose(self) -> tuple[np.ndarray, float]:
        pose = self.env.tool.pose
        return pose.p[0].cpu().numpy().astype(np.float64), _yaw_of(pose.q[0].cpu().numpy())

    def command(self, velocity: dict[str, float]) -> np.ndarray:
        """Normalised action for desired velocities (m/s, rad/s), clipped to the task's ranges."""
        v = np.array([velocity.get(axis, 0.0) for axis in self.spec.axes])
        v = np.clip(v, self.low, self.high)
        return (2 * (v - self.low) / (self.high - self.low) - 1).astype(np.float32)

    def move_to(self, target: np.ndarray, yaw: float | None = None, gain: float = 1.0) -> np.ndarray:
        current, current_yaw = self.controller_target()
        delta = (target - current) * CONTROL_FREQ * gain
        velocity = {"vx": delta[0], "vy": delta[1], "vz": delta[2]}
        if yaw is not None:
            velocity["yaw"] = _wrap_half_turn(yaw - current_yaw) * CONTROL_FREQ
        return self.command(velocity)

    def act(self) -> np.ndarray:
        raise NotImplementedError


class PushPolicy(ScriptedPolicy):
    """Put the closed fingers behind the tool's centre of mass and push it along the line to the target."""

    def reset(self) -> None:
        super().reset()
        tool = self.env.tools[self.env.current_tools[0]]
        self.footprint = tool_footprint(tool).astype(np.float64)

    def act(self) -> np.ndarray:
        com, yaw = self.tool_pose()
        target = self.env.target.pose.p[0].cpu().numpy()[:2]
        to_target = target - com[:2]
        distance = np.linalg.norm(to_target)
        if distance < 0.005:
            return self.command({})
        direction = to_target / distance
        c, s = math.cos(yaw), math.sin(yaw)
        footprint = self.footprint @ np.array([[c, s], [-s, c]])
        reach = float(np.max(footprint @ -direction))  # tool boundary behind the CoM
        hand = self.tcp()[:2]
        steer_from = self.controller_target()[0][:2]
        behind = float((com[:2] - hand) @ direction)
        lateral = (com[:2] - hand) - behind * direction
        if behind < 0.0 or np.linalg.norm(lateral) > 0.03:
            # Not lined up behind the CoM: go to the approach point behind the tool's outline.
            approach = com[:2] - direction * (reach + 0.03)
            delta = approach - steer_from
        else:
            # Lined up: push through the CoM, correcting sideways drift.
            delta = hand - steer_from + direction * min(0.6 * distance, 0.035) + lateral * 1.5
        v = delta * CONTROL_FREQ
        return self.command({"vx": v[0], "vy": v[1]})


class GraspingPolicy(ScriptedPolicy):
    """Shared by lift, sweep and hammer: hover over a graspable slice, descend, close, lift."""

    hover = 0.10

    def reset(self) -> None:
        super().reset()
        tool = self.env.tools[self.env.current_tools[0]]
        self.grasp = find_grasp(tool)

    def grasp_point(self) -> tuple[np.ndarray, float]:
        com, yaw = self.tool_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        g = self.grasp
        world = com + np.array([c * g.x - s * g.y, s * g.x + c * g.y, 0.0])
        world[2] = np.clip(
            g.z + com[2], FINGERTIP_BELOW_TCP + 0.003, self.spec.close_below + FINGERTIP_BELOW_TCP - 0.001
        )
        return world, yaw

    def grasp_step(self) -> np.ndarray | None:
        """One step of the grasp; None once the tool is held."""
        point, yaw = self.grasp_point()
        tcp = self.tcp()
        if self.phase == 0:  # hover above the slice, turned across it
            above = point + np.array([0, 0, self.hover])
            if np.linalg.norm(tcp[:2] - point[:2]) < 0.01 and abs(_wrap_half_turn(yaw - self.hand_yaw())) < 0.1:
                self.phase = 1
            return self.move_to(above if tcp[2] > point[2] + 0.05 else np.r_[point[:2], tcp[2] + 0.04], yaw)
        if self.phase == 1:  # descend: the height heuristic closes the gripper near the table
            if self.env._gripper_closed[0]:
                self.phase, self.steps_in_phase = 2, 0
            return self.move_to(point - np.array([0, 0, 0.004]), yaw)
        if self.phase == 2:  # let the fingers close
            self.steps_in_phase += 1
            if self.steps_in_phase >= 2:
                self.phase = 3
            return self.command({})
        return None

    def act(self) -> np.ndarray:
        if self.grasp is None:  # nothing on the tool fits between the fingers
            return self.command({})
        action = self.grasp_step()
        return action if action is not None else self.after_grasp()

    def after_grasp(self) -> np.ndarray:
        """What to do with the tool once it is held."""
        raise NotImplementedError


class LiftPolicy(GraspingPolicy):
    def after_grasp(self) -> np.ndarray:
        # Aim at the target height itself: success is a band of about +-0.9 cm around it, so
        # the 1 cm of headroom this policy once aimed for failed every lift.
        com, _ = self.tool_pose()
        return self.command({"vz": (LIFT_TARGET_HEIGHT - com[2]) * CONTROL_FREQ})


class SweepPolicy(GraspingPolicy):
    """Grasp, lift a little, bring the tool's long side behind the cylinder (+y), sweep to -y."""

    def after_grasp(self) -> np.ndarray:
        cylinder = self.env.cylinder.pose.p[0].cpu().numpy()
        com, yaw = self.tool_pose()
        tcp = self.tcp()
        offset = com[:2] - tcp[:2]  # where the held tool's CoM sits relative to the hand
        along_x = self.hand_yaw() + _wrap_half_turn(0.0 - yaw)  # hand yaw that lays the tool along x
        if self.phase == 3:  # lift clear and turn the tool's long axis along x
            if tcp[2] > 0.05 and abs(_wrap_half_turn(yaw)) < 0.15:
                self.phase = 4
            return self.move_to(np.r_[tcp[:2], 0.06], along_x)
        if self.phase == 4:  # over the +y side of the cylinder, then down to sweeping height
            goal = np.r_[np.array([cylinder[0], cylinder[1] + CYLINDER_RADIUS + 0.045]) - offset, 0.06]
            if np.linalg.norm(tcp[:2] - goal[:2]) < 0.015:
                goal[2] = 0.025
                if tcp[2] < 0.035:
                    self.phase = 5
            return self.move_to(goal, along_x)
        # sweep: move -y by what the cylinder still has to go, keeping the tool centred on it
        remaining = TARGET_Y - cylinder[1]
        if remaining > -0.004:
            return self.command({})
        current, _ = self.controller_target()
        step = np.array([0.6 * (cylinder[0] - com[0]), max(remaining, -0.04), 0.025 - current[2]])
        return self.move_to(current + step, along_x)


class HammerPolicy(GraspingPolicy):
    """Grasp the tool near its centre of mass, turn its long axis along y so that one end
    points at the nail, lower that end to the nail's height and drive it through the head.
    The wide hand then stays half a tool length away from the block."""

    def reset(self) -> None:
        super().reset()
        tool = self.env.tools[self.env.current_tools[0]]
        mesh = trimesh.load(str(tool.visual_path), force="mesh", process=False)
        (self.x0, _, z0), (self.x1, _, z1) = mesh.bounds
        self.z_mid = (z0 + z1) / 2

    def after_grasp(self) -> np.ndarray:
        head = self.env._nail_tip()[0].cpu().numpy() + np.array([0.0, SHAFT_LENGTH + HEAD_THICKNESS, 0.0])
        com, yaw = self.tool_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        ends = [com + np.array([c * x, s * x, self.z_mid]) for x in (self.x0, self.x1)]
        tip = min(ends, key=lambda p: p[1])  # the end nearer the block strikes
        tcp = self.tcp()
        reach = tip - tcp
        turn = self.hand_yaw() + _wrap_half_turn(math.pi / 2 - yaw)  # long axis along y
        safe = head[2] + 0.12
        strike_from = np.array([head[0], head[1] + 0.04, head[2]])
        if self.phase == 3:  # lift clear of the block and turn the long axis along y
            if tcp[2] > safe - 0.02 and abs(_wrap_half_turn(math.pi / 2 - yaw)) < 0.12:
                self.phase = 4
            return self.move_to(np.r_[tcp[:2], safe], turn)
        if self.phase == 4:  # the striking end above the point in front of the nail head
            if np.linalg.norm(tip[:2] - strike_from[:2]) < 0.015:
                self.phase = 5
            return self.move_to(np.r_[(strike_from - reach)[:2], safe], turn)
        if self.phase == 5:  # down to the nail's height
            if abs(tip[2] - head[2]) < 0.008:
                self.phase = 6
            return self.move_to(strike_from - reach, turn)
        # strike: drive the end through the head until the nail is home
        return self.move_to(np.array([head[0], head[1] - 0.04, head[2]]) - reach, turn, gain=1.5)


POLICIES = {"push": PushPolicy, "lift": LiftPolicy, "sweep": SweepPolicy, "hammer": HammerPolicy}


def scripted_policy(task: str, env: ToolTaskEnv) -> ScriptedPolicy:
    return POLICIES[task](env)
