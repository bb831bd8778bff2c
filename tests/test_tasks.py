"""The four ManiSkill tool tasks: API, spaces, horizons, determinism, state round trip,
reward bounds, every tool in every task, the scripted policies and bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import trimesh

from atla_ms.tasks import TASKS
from atla_ms.tools import ToolError, tool_names

TRAIN_TOOLS = ["hammer", "axe"]


def make(task: str, obs_mode: str = "state", **kwargs):
    env_id, _ = TASKS[task]
    kwargs.setdefault("tools", TRAIN_TOOLS)
    return gym.make(f"atla_ms.tasks:{env_id}", obs_mode=obs_mode, **kwargs)


@pytest.fixture(scope="module", params=list(TASKS))
def state_env(request):
    env = make(request.param)
    yield request.param, env
    env.close()


def _rollout(env, seed: int, steps: int):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs.clone()], []
    for _ in range(steps):
        obs, reward, *_ = env.step(env.action_space.sample())
        observations.append(obs.clone())
        rewards.append(float(reward))
    return torch.cat(observations), np.array(rewards)


def test_spaces_horizon_and_reward_bounds(state_env):
    task, env = state_env
    _, spec = TASKS[task]
    obs, info = env.reset(seed=1)
    assert env.action_space.shape == (len(spec.axes),)
    assert obs.shape == (1, env.observation_space.shape[-1])
    assert env.unwrapped.tool_name(info["tool_index"]) in TRAIN_TOOLS
    env.action_space.seed(1)
    for step in range(1, spec.horizon + 1):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert torch.isfinite(obs).all()
        assert 0.0 <= float(reward) <= spec.max_reward + 1e-6
        normalized = float(env.unwrapped.compute_normalized_dense_reward(None, None, info)[0])
        assert 0.0 <= normalized <= 1.0 + 1e-6
        if bool(terminated):
            break
        assert bool(truncated) == (step == spec.horizon)
    for key in spec.reward_weights:
        assert f"dist_{key}" in info and "success" in info


def test_same_seed_same_episode(state_env):
    _, env = state_env
    obs_a, rew_a = _rollout(env, seed=7, steps=6)
    obs_b, rew_b = _rollout(env, seed=7, steps=6)
    obs_c, _ = _rollout(env, seed=8, steps=6)
    assert torch.equal(obs_a, obs_b) and np.array_equal(rew_a, rew_b)
    assert not torch.equal(obs_a[0], obs_c[0]), "another seed gives another start"


def test_state_round_trip(state_env):
    _, env = state_env
    unwrapped = env.unwrapped
    env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(3):
        env.step(env.action_space.sample())
    state = unwrapped.get_state()
    actions = [env.action_space.sample() for _ in range(3)]
    after = [env.step(a)[0].clone() for a in actions]
    unwrapped.set_state(state)
    replay = [env.step(a)[0].clone() for a in actions]
    for a, b in zip(after, replay):
        # PhysX keeps contact caches outside the state: allow solver-level differences.
        assert torch.allclose(a, b, atol=2e-3), float((a - b).abs().max())


def test_tool_switch_reconfigures_only_when_needed(state_env):
    _, env = state_env
    name = env.unwrapped.tool_name
    _, info = env.reset(seed=0, options={"tool": "axe"})
    assert name(info["tool_index"]) == "axe"
    _, info = env.reset(seed=0, options={"tool": "hammer"})
    assert info["reconfigure"] and name(info["tool_index"]) == "hammer"
    _, info = env.reset(seed=1)
    assert not info["reconfigure"] and name(info["tool_index"]) == "hammer"
    _, info = env.reset(seed=1, options={"tool": "hammer"})
    assert not info["reconfigure"]


@pytest.mark.slow
@pytest.mark.parametrize("task", list(TASKS))
def test_every_tool_loads_and_stays_on_the_table(task):
    env = make(task, tools=tool_names())
    try:
        for name in tool_names():
            _, info = env.reset(seed=0, options={"tool": name})
            assert env.unwrapped.tool_name(info["tool_index"]) == name
            rest = env.unwrapped.tools[name].rest_height
            for _ in range(2):
                env.step(np.zeros(env.action_space.shape, np.float32))
            z = float(env.unwrapped.tool.pose.p[0, 2])
            assert 0.0 < z < rest + 0.03, f"{name} in {task}: tool at z={z:.3f} (rest {rest:.3f})"
    finally:
        env.close()


def test_positive_yaw_turns_the_hand_counter_clockwise():
    from atla_ms.tasks.scripted import _yaw_of

    env = make("lift")
    try:
        env.reset(seed=0)
        hand = env.unwrapped.agent.tcp
        before = _yaw_of(hand.pose.q[0].numpy())
        for _ in range(2):
            env.step(np.array([0.0, 0.0, 0.0, 1.0], np.float32))
        after = _yaw_of(hand.pose.q[0].numpy())
        turned = (after - before + np.pi) % (2 * np.pi) - np.pi
        assert turned == pytest.approx(2 * np.pi / 4 / 5, abs=0.08)
    finally:
        env.close()


def test_push_keeps_the_gripper_closed_and_lift_closes_it_near_the_table():
    push = make("push")
    try:
        push.reset(seed=0)
        _, _, _, _, info = push.step(np.zeros(3, np.float32))
        assert bool(info["gripper_closed"][0])
    finally:
        push.close()
    lift = make("lift", tools=["fork"])  # 4 mm thin: the fingertips reach the table over it
    try:
        lift.reset(seed=0)
        _, _, _, _, info = lift.step(np.zeros(4, np.float32))
        assert not bool(info["gripper_closed"][0])
        for _ in range(17):  # straight down at full speed, 2 cm per step from 30 cm, until it lands
            _, _, _, _, info = lift.step(np.array([0.0, 0.0, -1.0, 0.0], np.float32))
        assert bool(info["gripper_closed"][0])
        for _ in range(8):  # up again (the target first climbs back from below the table): re-opens above 5 cm
            _, _, _, _, info = lift.step(np.array([0.0, 0.0, 1.0, 0.0], np.float32))
        held = bool(info["is_grasped"][0])
        assert bool(info["gripper_closed"][0]) == held
    finally:
        lift.close()


@pytest.mark.parametrize("task", list(TASKS))
def test_rgb_observations_have_the_papers_views(task):
    env = make(task, obs_mode="rgb", tools=["hammer"])
    try:
        obs, _ = env.reset(seed=0)
        views = TASKS[task][1].views
        assert set(obs["sensor_data"]) == set(views)
        for view in views:
            rgb = obs["sensor_data"][view]["rgb"]
            assert rgb.shape == (1, 128, 128, 3) and rgb.dtype == torch.uint8
            assert rgb.float().std() > 5, f"{view} view is blank"
        obs, *_ = env.step(env.action_space.sample())
        assert obs["sensor_data"][views[0]]["rgb"].shape == (1, 128, 128, 3)
        assert "tool_pose" not in obs["extra"], "rgb observations carry no privileged tool state"
    finally:
        env.close()


@pytest.mark.slow
@pytest.mark.parametrize("task", list(TASKS))
def test_low_poly_robot_draws_the_same_scene(task):
    """The cameras see the decimated Panda as they see the full one (docs/tasks.md)."""
    from atla_ms.tasks.render_check import MAX_MAD, MIN_SSIM, compare_robot_meshes, within_bounds

    differences = compare_robot_meshes(task, poses=3)
    assert {d.view for d in differences} == set(TASKS[task][1].views)
    for d in differences:
        assert within_bounds(d), (
            f"{d.view} pose {d.pose}: MAD {d.mad:.2f} (<= {MAX_MAD}), SSIM {d.ssim:.3f} (>= {MIN_SSIM})"
        )
    assert max(d.step_mad for d in differences) > 2.0, "the yardstick never moved: the check would pass blindly"


def test_low_poly_robot_keeps_the_physics_and_the_state_layout():
    """Only the visual meshes differ: the same actions give bit-identical states."""
    from atla_ms.tasks.agent import LowPolyToolPanda
    from atla_ms.tasks.robot_meshes import triangle_counts

    full, low = make("lift", robot_meshes="full"), make("lift", robot_meshes="low")
    assert isinstance(low.unwrapped.agent, LowPolyToolPanda) and not isinstance(full.unwrapped.agent, LowPolyToolPanda)
    try:
        states = []
        for env in (full, low):
            env.reset(seed=3)
            env.action_space.seed(3)
            for _ in range(15):
                env.step(env.action_space.sample())
            states.append(env.unwrapped.get_state())
        assert torch.equal(states[0], states[1])
    finally:
        full.close()
        low.close()
    counts = triangle_counts()
    assert sum(low for _, low in counts.values()) < 0.15 * sum(full for full, _ in counts.values())


def test_one_env_controller_matches_maniskills():
    """The numpy step of the end-effector controller gives ManiSkill's targets and states (to
    float32 rounding) on a task whose physics does not amplify rounding (lift)."""
    import types

    from mani_skill.agents.controllers.pd_ee_pose import PDEEPoseController

    ours, stock = make("lift"), make("lift")
    arm = stock.unwrapped.agent.controller.controllers["arm"]
    arm.set_action = types.MethodType(PDEEPoseController.set_action, arm)
    fast = ours.unwrapped.agent.controller.controllers["arm"]
    try:
        for env in (ours, stock):
            env.reset(seed=5)
            env.action_space.seed(5)
        for _ in range(20):
            action = ours.action_space.sample()
            ours.step(action)
            stock.step(action)
            targets = [e.unwrapped.agent.controller.controllers["arm"]._target_pose.raw_pose for e in (ours, stock)]
            assert torch.allclose(*targets, atol=1e-5)
            assert torch.allclose(ours.unwrapped.get_state(), stock.unwrapped.get_state(), atol=1e-3)
        assert fast.one_env_steps == 20, "the numpy path was the one taken"
    finally:
        ours.close()
        stock.close()


def test_one_env_controller_composes_rotations_as_maniskill_does():
    """The tasks only turn about z, where any Euler convention agrees: check all three axes."""
    from mani_skill.utils.geometry.rotation_conversions import (
        euler_angles_to_matrix,
        matrix_to_quaternion,
        quaternion_multiply,
    )

    from atla_ms.tasks.agent import next_target

    rng = np.random.default_rng(0)
    for _ in range(50):
        delta = rng.uniform(-0.5, 0.5, 6).astype(np.float32)
        quaternion = rng.normal(size=4).astype(np.float32)
        previous = np.concatenate([rng.normal(size=3), quaternion / np.linalg.norm(quaternion)]).astype(np.float32)
        rotation = quaternion_multiply(
            matrix_to_quaternion(euler_angles_to_matrix(torch.from_numpy(delta[3:])[None], "XYZ")),
            torch.from_numpy(previous[3:])[None],
        )[0].numpy()
        position, ours = next_target(previous, delta)
        assert np.allclose(position, previous[:3] + delta[:3]) and np.allclose(ours, rotation, atol=1e-6)


def test_low_poly_cache_is_built_once_and_whole(tmp_path, monkeypatch):
    from atla_ms.tasks import robot_meshes

    build = robot_meshes.low_poly_panda_urdf.__wrapped__  # past the per-process memo
    urdf = build(tmp_path)

    def decimate_again(*args):
        raise AssertionError("the cache was built a second time")

    monkeypatch.setattr(robot_meshes, "decimate_glb", decimate_again)
    assert build(tmp_path) == urdf
    text = urdf.read_text()
    for mesh in robot_meshes._visual_meshes(text):
        assert (urdf.parent / mesh).is_file(), f"{mesh} missing from the cache"
    assert "/collision/" in text and str(robot_meshes.full_panda_urdf().parent) in text
    assert [p.name for p in tmp_path.iterdir()] == [urdf.parent.name], "a staging folder was left behind"


def test_unknown_robot_meshes_is_refused():
    with pytest.raises(ValueError, match="robot_meshes must be one of 'low', 'full'"):
        make("push", robot_meshes="medium")


def test_gym_make_in_a_fresh_interpreter():
    code = (
        "import gymnasium as gym; env = gym.make('atla_ms.tasks:ToolHammer-v1', tools=['hammer']); "
        "obs, info = env.reset(seed=0); "
        "print(env.unwrapped.tool_name(info['tool_index']), tuple(env.action_space.shape))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "hammer (4,)"


@pytest.mark.slow
def test_scripted_push_and_lift_solve_the_tools_they_handle():
    """The scripted policies prove the tasks solvable; see docs/tasks.md for per-tool figures."""
    from atla_ms.tasks.demo import demo_episode

    push = [demo_episode("push", name) for name in ("knife", "wrench", "spatula")]
    assert np.mean([r.final_normalized_reward for r in push]) >= 0.6
    lift = [demo_episode("lift", name) for name in ("knife", "wrench", "screwdriver")]
    assert np.mean([r.final_normalized_reward for r in lift]) >= 0.8
    assert all(r.success for r in lift), "lift's success is reachable within its 25 steps"


@pytest.mark.slow
def test_lift_phases_reads_the_state_layout_the_env_writes():
    """scripts/lift_phases.py reads hand, gripper and tool heights at fixed places of the flat
    state; on a scripted lift they must say what the env's own info says."""
    import importlib.util
    from types import SimpleNamespace

    from atla_ms.tasks.episode import make_task_env, run_episode
    from atla_ms.tasks.scripted import scripted_policy

    path = Path(__file__).parents[1] / "scripts" / "lift_phases.py"
    spec = importlib.util.spec_from_file_location("lift_phases", path)
    lift_phases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lift_phases)
    env = make_task_env("lift", tools=["knife"], tool="knife")
    try:
        actor = scripted_policy("lift", env.unwrapped)
        steps = run_episode(
            env, lambda _: actor.act(), 0, on_reset=actor.reset, observe=lambda obs: np.asarray(obs[0], np.float32)
        )
    finally:
        env.close()
    phases = lift_phases.phases(SimpleNamespace(obs={"state": np.stack(steps.observations)}))
    closed = [i + 1 for i, info in enumerate(steps.infos) if bool(info["gripper_closed"][0])]
    assert phases["gripper closed"] == 1.0 and phases["closed at step"] == closed[0]
    assert phases["tool raised 2 cm"] == 1.0 and phases["hand rose 2 cm after"] == 1.0
    assert phases["success at the end"] == float(steps.succeeded_at_end) == 1.0


@pytest.mark.slow
def test_lift_horizon_runs_past_the_task_horizon():
    """scripts/lift_horizon.py runs episodes longer than lift's 25 steps: the env made with a
    longer ``max_episode_steps`` really steps that far, and the scripted lift, which first
    succeeds at step 23-24, is inside the band by step 25 as the env's own info says."""
    import importlib.util

    from atla_ms.tasks.episode import make_task_env
    from atla_ms.tasks.scripted import scripted_policy

    path = Path(__file__).parents[1] / "scripts" / "lift_horizon.py"
    spec = importlib.util.spec_from_file_location("lift_horizon", path)
    lift_horizon = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lift_horizon)
    env = make_task_env("lift", tools=["knife"], tool="knife", max_episode_steps=32)
    try:
        actor = scripted_policy("lift", env.unwrapped)
        inside = lift_horizon.in_band_by_step(env, lambda _: actor.act(), 0, 32, on_reset=actor.reset)
        assert len(env.unwrapped.elapsed_steps) == 1 and int(env.unwrapped.elapsed_steps[0]) == 32
    finally:
        env.close()
    assert len(inside) == 32 and not any(inside[:20]) and any(inside[21:25])


# --- bad input ---------------------------------------------------------------------------------


def test_unknown_tool_name_is_one_clear_error():
    with pytest.raises(ToolError, match="unknown tool 'lightsaber'"):
        make("push", tools=["lightsaber"])
    env = make("push")
    try:
        with pytest.raises(ToolError, match="unknown tool 'lightsaber'"):
            env.reset(options={"tool": "lightsaber"})
    finally:
        env.close()


def test_unknown_reset_option_is_one_clear_error():
    env = make("lift")
    try:
        with pytest.raises(ValueError, match="unknown reset option.*'tol'"):
            env.reset(options={"tol": "hammer"})
        with pytest.raises(ValueError, match=r"action has shape \(1, 3\)"):
            env.step(np.zeros(3, np.float32))
        with pytest.raises(ValueError, match="NaN"):
            env.step(np.full(4, np.nan, np.float32))
    finally:
        env.close()


def test_tool_too_large_for_the_task(tmp_path, monkeypatch):
    from atla_ms.tools.importer import import_mesh

    monkeypatch.setenv("ATLA_MS_TOOLS_DIR", str(tmp_path))
    src = tmp_path / "pole.stl"
    trimesh.creation.box(extents=[0.6, 0.03, 0.03]).export(src)
    import_mesh(src, "long-pole")
    with pytest.raises(ToolError, match="'long-pole' is 0.60 m long"):
        make("sweep", tools=["long-pole"])


def test_wrong_control_mode_is_refused():
    with pytest.raises(ValueError, match="control_mode must be"):
        make("push", control_mode="pd_joint_pos")


def test_the_pointcloud_picture_shows_the_scene(tmp_path, capsys):
    """`atla-ms tasks pointcloud`: the fused points of every camera, in the work area."""
    from atla_ms.cli import main as cli
    from atla_ms.tasks.pointcloud import WORK_AREA, scene_points

    xyz, rgb = scene_points("push", "hammer")
    assert len(xyz) > 5000 and rgb.shape == (len(xyz), 3)
    assert (xyz[:, 0] > WORK_AREA[0][0]).all() and (abs(xyz[:, 1]) < WORK_AREA[1]).all()
    assert cli(["tasks", "pointcloud", "--task", "lift", "--out", str(tmp_path / "lift.png")]) == 0
    assert (tmp_path / "lift.png").stat().st_size > 20_000 and "wrote" in capsys.readouterr().out


def test_closing_the_last_camera_env_keeps_the_renderer_for_the_next():
    """SAPIEN tears its renderer down with the last render system, and the next camera env
    would build it again (seconds on lavapipe): the tasks hold one render system, on the
    envs' device, for the rest of the process."""
    import gc

    from atla_ms.tasks import base
    from atla_ms.tasks.episode import make_task_env

    env = make_task_env("push", "rgb", tools=["hammer"])
    device = env.unwrapped._render_device
    env.close()
    del env
    gc.collect()
    kept = base._kept_render_system
    assert kept is not None and kept.device.name == device.name, "a render system outlives the closed env"
    again = make_task_env("push", "rgb", tools=["hammer"])
    assert again.reset(seed=0)[0]["sensor_data"], "the next camera env renders through it"
    again.close()
    assert base._kept_render_system is kept, "one for the process, not one per env"
