"""What the four tool tasks share: table scene, Panda, 5 Hz velocity control, gripper
heuristic, tool loading and switching, reward normalisation and the workspace limits.

Positions in the task specs are given in the frame of the original environments, whose robot
base was at the origin; ManiSkill's ``TableSceneBuilder`` puts the Panda base at
``x = ROBOT_BASE_X``. The env converts its spec to the world frame once
(:meth:`TaskSpec.in_world`, ``self.world_spec``); task files convert their constants with
:func:`world`.

Each task file states its own rules: ``evaluate`` (distances and success),
``compute_dense_reward`` and ``_get_obs_extra``. What they share is here: tool loading and
switching, the gripper heuristic, distances normalised by their start values
(:meth:`ToolTaskEnv._normalize`), the workspace limit, the state round trip, the cameras.

All task code is batched (torch, leading env dimension). On the CPU backend ``num_envs`` is 1;
on the GPU backend each sub-scene can hold a different tool (``Actor.merge``), assigned
round-robin from the ``tools`` list, see :meth:`ToolTaskEnv._assign_tools`.
"""

from __future__ import annotations

import numpy as np
import sapien
import torch
from gymnasium import spaces
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.utils import common
from mani_skill.utils.geometry.rotation_conversions import quaternion_raw_multiply
from mani_skill.utils.scene_builder.table import TableSceneBuilder
from mani_skill.utils.structs import Actor, Pose
from mani_skill.utils.structs.types import GPUMemoryConfig, SimConfig

from atla_ms.choices import RobotMeshes
from atla_ms.choices import options as choices_of
from atla_ms.tasks.agent import CONTROL_MODE, FINGERTIP_BELOW_TCP, LowPolyToolPanda, ToolPanda
from atla_ms.tasks.cameras import camera_config, render_camera
from atla_ms.tasks.spec import CONTROL_FREQ, ROBOT_BASE_X, TaskSpec, closeness, tool_footprint, yaw_quaternion
from atla_ms.tools import Tool, ToolError, get_tool, tool_names
from atla_ms.tools.loader import build_tool

#: Options ``reset`` accepts: ManiSkill's own plus ``tool``.
RESET_OPTIONS = frozenset({"tool", "env_idx", "reconfigure", "reset_to_env_states"})
AXES = {"vx": 0, "vy": 1, "vz": 2, "yaw": 5}

_kept_render_system: sapien.render.RenderSystem | None = None


def keep_renderer_alive(device: sapien.Device | None) -> None:
    """Hold one render system for the rest of the process. SAPIEN tears its renderer down
    with the last render system, and the next env with a camera builds it again: 6 s on
    lavapipe (measured), paid by every video and every camera env that follows a closed one.
    (SAPIEN renders on one device per process, so one is enough.)"""
    global _kept_render_system
    if device is not None and _kept_render_system is None:
        _kept_render_system = sapien.render.RenderSystem(device)


class ToolTaskEnv(BaseEnv):
    """Base class of the tool tasks; subclasses set ``task_spec`` and add their task objects."""

    SUPPORTED_ROBOTS = [ToolPanda.uid]
    # SUPPORTED_OBS_MODES: ManiSkill's own (state first, so the default; any camera textures;
    # point clouds). The tasks' cameras and privileged state serve all of them (docs/tasks.md).
    agent: ToolPanda
    task_spec: TaskSpec

    def __init__(
        self,
        *args,
        robot_uids=ToolPanda.uid,
        tools=None,
        tool=None,
        tools_dir=None,
        robot_meshes: RobotMeshes = "low",
        **kwargs,
    ):
        if robot_meshes not in choices_of(RobotMeshes):
            allowed = ", ".join(map(repr, choices_of(RobotMeshes)))
            raise ValueError(f"robot_meshes must be one of {allowed}, not {robot_meshes!r}")
        #: "low": the Panda drawn with decimated visual meshes (cheap cameras, same physics);
        #: "full": ManiSkill's meshes, for videos and previews.
        self.robot_meshes = robot_meshes
        if robot_uids != ToolPanda.uid:
            raise ValueError(
                f"tool tasks drive the Panda through their own velocity controller and gripper heuristic; "
                f"robot_uids must be {ToolPanda.uid!r}, not {robot_uids!r}"
            )
        control_mode = kwargs.setdefault("control_mode", CONTROL_MODE)
        if control_mode != CONTROL_MODE:
            raise ValueError(
                f"tool tasks take {len(self.task_spec.axes)}-D Cartesian velocity actions; "
                f"control_mode must be {CONTROL_MODE!r}, not {control_mode!r}"
            )
        if "render_backend" not in kwargs and not torch.cuda.is_available():
            kwargs["render_backend"] = "cpu"  # what ManiSkill falls back to anyway, minus its warning
        self._tools_dir = tools_dir
        self.world_spec = self.task_spec.in_world()
        names = list(tools) if tools is not None else tool_names("train", tools_dir=tools_dir)
        if not names:
            raise ToolError("tools is empty: give at least one tool name (see 'atla-ms tools list')")
        self.tools: dict[str, Tool] = {name: self._checked_tool(name) for name in names}
        first = tool if tool is not None else names[0]
        self._requested_tools = [first] if isinstance(first, str) else list(first)
        super().__init__(*args, robot_uids=robot_uids, **kwargs)
        keep_renderer_alive(self._render_device)
        low, high = np.array(self.task_spec.low, np.float32), np.array(self.task_spec.high, np.float32)
        self._vel_low = common.to_tensor(low, device=self.device)
        self._vel_high = common.to_tensor(high, device=self.device)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(len(self.task_spec.axes),), dtype=np.float32)
        self.action_space = (
            self.single_action_space
            if self.num_envs == 1
            else spaces.Box(-1.0, 1.0, shape=(self.num_envs, len(self.task_spec.axes)), dtype=np.float32)
        )

    # --- tools -------------------------------------------------------------------------------

    def _checked_tool(self, name: str) -> Tool:
        tool = get_tool(name, tools_dir=self._tools_dir)
        size = max(tool.dimensions)
        if size > self.task_spec.max_tool_size:
            raise ToolError(
                f"tool {name!r} is {size:.2f} m long; "
                f"{type(self).__name__} accepts tools up to {self.task_spec.max_tool_size} m "
                "(re-import it with a smaller --scale)"
            )
        return tool

    def _assign_tools(self) -> list[str]:
        """The tool of each sub-scene: the requested ones, repeated round-robin."""
        req = self._requested_tools
        return [req[i % len(req)] for i in range(self.num_envs)]

    @property
    def current_tools(self) -> list[str]:
        return list(self._scene_tools)

    def reset(self, seed=None, options=None):
        options = dict(options or {})
        unknown = sorted(set(options) - RESET_OPTIONS)
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {', '.join(map(repr, unknown))}; "
                f"{type(self).__name__} accepts {', '.join(sorted(RESET_OPTIONS))}"
            )
        if "tool" in options:
            requested = options.pop("tool")
            requested = [requested] if isinstance(requested, str) else list(requested)
            for name in requested:
                if name not in self.tools:
                    self.tools[name] = self._checked_tool(name)
            self._requested_tools = requested
            # A different tool needs a new scene; the same tool is only re-posed.
            if self._assign_tools() != getattr(self, "_scene_tools", None):
                options["reconfigure"] = True
        return super().reset(seed=seed, options=options)

    # --- scene -------------------------------------------------------------------------------

    @property
    def _default_sim_config(self):
        return SimConfig(
            sim_freq=self.task_spec.sim_freq,
            control_freq=CONTROL_FREQ,
            gpu_memory_config=GPUMemoryConfig(found_lost_pairs_capacity=2**25, max_rigid_patch_count=2**18),
        )

    def _load_agent(self, options: dict):
        pose = sapien.Pose(p=[ROBOT_BASE_X, 0, 0])
        if self.robot_meshes == "low" and self.robot_uids == ToolPanda.uid:
            self.agent = LowPolyToolPanda(self.scene, self._control_freq, self._control_mode, initial_pose=pose)
        else:
            super()._load_agent(options, pose)

    def _load_scene(self, options: dict):
        self.table_scene = TableSceneBuilder(env=self, robot_init_qpos_noise=0.0)
        self.table_scene.build()
        self._scene_tools = self._assign_tools()
        built: list[Actor] = []
        for name in dict.fromkeys(self._scene_tools):
            idxs = [i for i, n in enumerate(self._scene_tools) if n == name]
            tool = self.tools[name]
            pose = sapien.Pose(p=[0.0, 0.0, tool.rest_height + 0.5])
            built.append(
                build_tool(
                    self.scene, tool, name=f"tool-{name}", mass=self.task_spec.tool_mass, pose=pose, scene_idxs=idxs
                )
            )
        self.tool = built[0] if len(built) == 1 else Actor.merge(built, name="tool")
        order = list(self.tools)
        self._scene_tool_index = torch.tensor([order.index(n) for n in self._scene_tools], device=self.device)
        per_env = [self.tools[n] for n in self._scene_tools]
        self._tool_rest_height = common.to_tensor(
            np.array([t.rest_height for t in per_env], np.float32), device=self.device
        )
        self._tool_footprint = common.to_tensor(np.stack([tool_footprint(t) for t in per_env]), device=self.device)
        self._load_task_objects()

    def _load_task_objects(self):
        """Hook: build the task's own objects (cylinder, block, nail)."""

    # --- episode initialisation --------------------------------------------------------------

    def _uniform(self, b: int, lo_hi: tuple[float, float]) -> torch.Tensor:
        lo, hi = lo_hi
        return lo + (hi - lo) * torch.rand(b, device=self.device)

    def _after_reconfigure(self, options: dict):
        super()._after_reconfigure(options)
        # Per-env task state: the gripper heuristic and the reward normalisers.
        self._gripper_closed = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        self._reference = torch.ones(self.num_envs, len(self.task_spec.reward_weights), device=self.device)
        self._needs_reference = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        with torch.device(self.device):
            self.table_scene.initialize(env_idx)
            self._place_end_effector(env_idx)
            self._initialize_task(env_idx)
            self._gripper_closed[env_idx] = self.task_spec.gripper == "closed"
            self._needs_reference[env_idx] = True

    def _place_end_effector(self, env_idx: torch.Tensor):
        """Solve IK for the sampled start pose of the fingertip centre (TCP), gripper down."""
        b = len(env_idx)
        s = self.world_spec.ee_start
        xyz = torch.stack([self._uniform(b, s["x"]), self._uniform(b, s["y"]), self._uniform(b, s["z"])], 1)
        yaw = self._uniform(b, s["yaw"])
        q_down = torch.tensor([0.0, 1.0, 0.0, 0.0]).expand(b, 4)  # rest orientation: fingers down
        q = quaternion_raw_multiply(yaw_quaternion(yaw), q_down)
        rest = torch.as_tensor(ToolPanda.keyframes["rest"].qpos, dtype=torch.float32)
        qpos = rest.repeat(b, 1)
        kinematics = self.agent.controller.controllers["arm"].kinematics
        base = self.agent.robot.pose.p[env_idx]
        for i in range(b):
            target = Pose.create_from_pq(xyz[i : i + 1] - base[i : i + 1], q[i : i + 1])
            solution = kinematics.compute_ik(target, qpos[i : i + 1])
            if solution is None:
                raise RuntimeError(f"IK found no arm pose for the start pose {xyz[i].tolist()}")
            qpos[i, : solution.shape[-1]] = solution[0]
        qpos[:, -2:] = 0.0 if self.task_spec.gripper == "closed" else 0.04
        self.agent.reset(qpos)

    def _place_tool(self, env_idx: torch.Tensor, keep_out: tuple[str, float] | None = None):
        """Put the tool in its resting pose at a random position and yaw.

        ``keep_out=(axis, bound)`` shifts the tool along +axis until its rotated footprint
        lies beyond ``bound`` (world frame; so that it cannot start inside the hand or the
        cylinder).
        """
        b = len(env_idx)
        s = self.world_spec.tool_spawn
        yaw = self._uniform(b, s["yaw"])
        xy = torch.stack([self._uniform(b, s["x"]), self._uniform(b, s["y"])], 1)
        if keep_out is not None:
            axis, bound = keep_out
            k = 0 if axis == "x" else 1
            c, si = torch.cos(yaw)[:, None], torch.sin(yaw)[:, None]
            fp = self._tool_footprint[env_idx]
            rotated = torch.stack([c * fp[..., 0] - si * fp[..., 1], si * fp[..., 0] + c * fp[..., 1]], -1)
            lowest = rotated[..., k].min(1).values
            xy[:, k] = torch.maximum(xy[:, k], bound - lowest)
        z = self._tool_rest_height[env_idx] + 1e-3
        self.tool.set_pose(Pose.create_from_pq(torch.cat([xy, z[:, None]], 1), yaw_quaternion(yaw)))
        self.tool.set_linear_velocity(torch.zeros(b, 3))
        self.tool.set_angular_velocity(torch.zeros(b, 3))

    def _initialize_task(self, env_idx: torch.Tensor):
        """Hook: place the tool and the task objects."""
        raise NotImplementedError

    # --- control -----------------------------------------------------------------------------

    def _step_action(self, action):
        if action is None:
            return super()._step_action(None)
        a = common.to_tensor(action, device=self.device).float()
        if a.ndim == 1:
            a = a[None]
        if a.shape != (self.num_envs, len(self.task_spec.axes)):
            raise ValueError(
                f"action has shape {tuple(a.shape)}; "
                f"{type(self).__name__} takes ({self.num_envs}, {len(self.task_spec.axes)}) "
                f"or ({len(self.task_spec.axes)},): "
                f"{', '.join(self.task_spec.axes)} in [-1, 1]"
            )
        if not torch.isfinite(a).all():
            raise ValueError("action contains NaN or infinity")
        a = a.clamp(-1.0, 1.0)
        velocity = self._vel_low + (a + 1.0) / 2.0 * (self._vel_high - self._vel_low)
        delta = torch.zeros(self.num_envs, 6, device=self.device)
        for column, axis in enumerate(self.task_spec.axes):
            delta[:, AXES[axis]] = velocity[:, column] / CONTROL_FREQ
        # Measured: with the target-delta controller in the root-aligned body frame a positive
        # rz turns the hand counter-clockwise seen from above, as the action's yaw means; no
        # sign flip is needed here (tests/test_tasks.py checks the direction).
        gripper = torch.where(self._update_gripper(), -1.0, 1.0)[:, None]
        super()._step_action(torch.cat([delta, gripper], 1))
        return a

    def _update_gripper(self) -> torch.Tensor:
        """The paper's height heuristic: close low, re-open high unless something is held."""
        if self.task_spec.gripper == "closed":
            return torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        z = self.agent.tcp.pose.p[:, 2] - FINGERTIP_BELOW_TCP  # fingertip height
        held = self._held  # from the last evaluate(): nothing has moved since

        closed = self._gripper_closed | (z < self.task_spec.close_below)
        closed = closed & ~((z > self.task_spec.open_above) & ~held)
        self._gripper_closed = closed
        return closed

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        # Success does not end an episode: the paper's tasks run for a fixed horizon.
        return obs, reward, info["fail"].clone(), truncated, info

    # --- evaluation and reward: what every task's evaluate() and reward build on ---------

    def _normalize(self, distances: dict[str, torch.Tensor]) -> dict:
        """The info every task reports: its distances (``dist_*``), each divided by its value
        at the start of the episode (``norm_dist_*``), ``fail`` once the hand leaves the
        workspace, whether the tool is grasped and the gripper state. The task adds ``success``."""
        names = list(self.task_spec.reward_weights)
        stacked = torch.stack([distances[k] for k in names], 1)
        if self._needs_reference.any():
            fresh = self._needs_reference
            self._reference[fresh] = stacked[fresh].clamp_min(1e-3)
            self._needs_reference[:] = False
        info = {f"dist_{k}": v for k, v in distances.items()}
        info.update({f"norm_dist_{k}": stacked[:, i] / self._reference[:, i] for i, k in enumerate(names)})
        tcp = self.agent.tcp.pose.p
        inside = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        for k, axis in enumerate("xyz"):
            if axis in self.world_spec.workspace:
                lo, hi = self.world_spec.workspace[axis]
                inside &= (tcp[:, k] >= lo) & (tcp[:, k] <= hi)
        info["fail"] = ~inside
        info["is_grasped"] = self._held = self._tool_grasped()
        info["gripper_closed"] = self._gripper_closed.clone()
        return info

    def _tool_grasped(self) -> torch.Tensor:
        """ManiSkill's grasp test (contact forces on both fingers), asked only where the answer
        can be yes: a gripper held closed from the start (push) pinches nothing, and an open
        one holds nothing. The contact queries are most of a state step's evaluation time."""
        if self.task_spec.gripper == "closed" or not bool(self._gripper_closed.any()):
            return torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        return self.agent.is_grasping(self.tool)

    def _closed_enough(self, info: dict, distance: str) -> torch.Tensor:
        """Success: ``distance`` has closed by the spec's fraction of its start value."""
        return info[f"norm_dist_{distance}"] <= 1.0 - self.task_spec.success_fraction

    def _weighted_reward(self, info: dict) -> torch.Tensor:
        """The paper's reward: sum over the spec's weights of ``w * max(0, 1 - d / d0)``."""
        return sum(w * closeness(info[f"norm_dist_{k}"]) for k, w in self.task_spec.reward_weights.items())

    def compute_normalized_dense_reward(self, obs, action, info):
        return self.compute_dense_reward(obs, action, info) / self.task_spec.max_reward

    def _hand_obs(self) -> dict[str, torch.Tensor]:
        """What every task observes of the robot besides its joints: hand pose and gripper state."""
        return dict(tcp_pose=self.agent.tcp.pose.raw_pose, gripper_closed=self._gripper_closed.float()[:, None])

    def get_info(self):
        """ManiSkill's info, tensors only: the tool of each sub-scene is ``tool_index``, a row of
        :attr:`tool_names` (:meth:`tool_name` turns it back into a name)."""
        info = super().get_info()
        info["tool_index"] = self._scene_tool_index.clone()
        return info

    @property
    def tool_names(self) -> list[str]:
        """The tools this env knows, in the order it met them: what ``info["tool_index"]`` indexes."""
        return list(self.tools)

    def tool_name(self, index) -> str | list[str]:
        """The name of a ``tool_index`` (a tensor of one sub-scene's, or of each of them)."""
        names, rows = self.tool_names, torch.as_tensor(index).reshape(-1).tolist()
        return names[rows[0]] if self.num_envs == 1 else [names[i] for i in rows]

    # --- state -------------------------------------------------------------------------------
    # ManiSkill's flat set_state restores only the simulator; the end-effector controller's
    # target, the gripper heuristic and the reward references are state too, so that an
    # episode replays exactly from a saved state.

    def get_state_dict(self):
        state = super().get_state_dict()
        state["task"] = {
            "gripper_closed": self._gripper_closed.float()[:, None],
            "needs_reference": self._needs_reference.float()[:, None],
            "reference": self._reference.clone(),
        }
        return state

    def set_state_dict(self, state: dict, env_idx: torch.Tensor = None):
        super().set_state_dict(state, env_idx)
        if "controller" in state:
            self.agent.set_controller_state(state["controller"])
        task = state.get("task")
        if task is not None:
            idx = slice(None) if env_idx is None else env_idx
            self._gripper_closed[idx] = task["gripper_closed"][:, 0] > 0.5
            self._needs_reference[idx] = task["needs_reference"][:, 0] > 0.5
            self._reference[idx] = task["reference"]
        self._held = self._tool_grasped()

    def set_state(self, state, env_idx: torch.Tensor = None):
        state = common.to_tensor(state, device=self.device)
        self.set_state_dict(_unflatten_like(self.get_state_dict(), state), env_idx)

    # --- cameras -----------------------------------------------------------------------------

    @property
    def _default_sensor_configs(self):
        hand = self.agent.robot.links_map["panda_hand"]
        return [camera_config(view, self.task_spec, hand) for view in self.task_spec.views]

    @property
    def _default_human_render_camera_configs(self):
        return render_camera()


def _unflatten_like(template: dict, flat: torch.Tensor, start: int = 0):
    """Inverse of ManiSkill's ``flatten_state_dict`` for a state dict shaped like ``template``."""

    def walk(node: dict, offset: int) -> tuple[dict, int]:
        out = {}
        for key, value in node.items():
            if isinstance(value, dict):
                out[key], offset = walk(value, offset)
                continue
            width = 1 if value.ndim == 1 else value.shape[-1]
            out[key] = flat[:, offset : offset + width]
            offset += width
        return out, offset

    result, end = walk(template, start)
    if end != flat.shape[-1]:
        raise ValueError(f"state vector has {flat.shape[-1]} entries; this environment's state has {end}")
    return result
