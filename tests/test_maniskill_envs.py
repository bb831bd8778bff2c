"""ManiSkill's own CPU environment tests (mani_skill 3.0.1: tests/test_envs.py and the CPU
tests of tests/test_wrappers.py), adapted to the four tool tasks with as few changes as
possible, so that a ManiSkill user meets the conventions there: ``gym.make`` defaults to the
state observation, every documented observation mode works, info holds tensors only,
seeded resets and state round trips are exact, and RecordEpisode records with info on the
video.

Every test function runs on every task; every observation mode ManiSkill documents runs on
at least one task (the camera-heavy ones mostly on push, which has one camera). Cases that
do not apply run as checks of the refusal, and say why; ManiSkill's multi-agent test is left
out (it runs on its two-robot tasks only, and the tool tasks are single-arm).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from mani_skill.utils import common
from mani_skill.utils.wrappers import RecordEpisode
from mani_skill.utils.wrappers.gymnasium import CPUGymWrapper
from mani_skill.vector.wrappers.gymnasium import ManiSkillVectorEnv

import atla_ms.tasks  # noqa: F401  (registers the tasks)
from atla_ms.tasks import TASKS

pytestmark = pytest.mark.slow  # about a minute on 2 cores, mostly cameras and videos

ENV_IDS = [env_id for env_id, _ in TASKS.values()]
PUSH, LIFT, SWEEP, HAMMER = ENV_IDS
TOOLS = ["hammer"]
"""One tool keeps each env's scene small; the tasks load any tool alike."""

#: ManiSkill's test observation modes and the others its docs name, each on at least one task.
#: state, pointcloud, rgb+depth+segmentation and depth+state on every task.
WRAPPED_OBS_MODES = [
    *((env_id, mode) for env_id in ENV_IDS
      for mode in ("state_dict", "state", "pointcloud", "rgb+depth+segmentation", "depth+state")),
    (PUSH, "rgbd"), (LIFT, "rgbd"), (HAMMER, "rgbd"),
    (PUSH, "none"), (PUSH, "rgb"), (PUSH, "depth"), (PUSH, "segmentation"), (PUSH, "rgb+depth"),
    (PUSH, "rgb+segmentation"), (PUSH, "depth+segmentation"),
    (PUSH, "state_dict+rgb"), (PUSH, "state+rgb+segmentation"), (PUSH, "rgb+state"),
    (PUSH, "position"), (PUSH, "normal"), (PUSH, "albedo"), (PUSH, "sensor_data"),
]  # fmt: skip
UNWRAPPED_OBS_MODES = [
    (PUSH, "rgbd"), (PUSH, "pointcloud"), (LIFT, "rgb"), (SWEEP, "depth+segmentation"), (HAMMER, "state"),
]  # fmt: skip
#: ManiSkill's single-arm control modes and robots, which the tasks refuse by design.
CONTROL_MODES = ["pd_joint_delta_pos", "pd_joint_pos", "pd_ee_delta_pose", "pd_ee_delta_pos"]
ROBOTS = ["panda", "xmate3_robotiq"]


def make(env_id: str, **kwargs):
    if kwargs.get("obs_mode") in ("normal", "albedo"):
        # ManiSkill's default camera shader draws neither (PickCube-v1 gives empty textures too).
        kwargs["sensor_configs"] = dict(shader_pack="default")
    return gym.make(env_id, tools=TOOLS, **kwargs)


def assert_isinstance(value, types) -> None:
    types = tuple(types) if isinstance(types, list | tuple) else (types,)
    if isinstance(value, dict):
        for item in value.values():
            assert_isinstance(item, types)
    else:
        assert isinstance(value, types), f"{type(value).__name__} is not one of {[t.__name__ for t in types]}"


def assert_obs_equal(a, b) -> None:
    a, b = common.to_numpy(a), common.to_numpy(b)
    if not isinstance(a, dict):
        np.testing.assert_allclose(a, b, atol=1e-4)
        return
    a, b = common.flatten_dict_keys(a), common.flatten_dict_keys(b)
    assert a.keys() == b.keys()
    for key, value in a.items():
        if value.dtype == np.uint8:
            np.testing.assert_allclose(np.float32(value), np.float32(b[key]), atol=1, err_msg=key)
        elif np.issubdtype(value.dtype, np.integer):
            np.testing.assert_equal(value, b[key], err_msg=key)
        else:
            np.testing.assert_allclose(value, b[key], atol=1e-4, err_msg=key)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_all_envs(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset()
    assert env.unwrapped.obs_mode == "state" and obs.shape[-1] > 0, "state is the default, as in ManiSkill's tasks"
    for _ in range(5):
        env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize("env_id, obs_mode", WRAPPED_OBS_MODES)
def test_envs_obs_modes(env_id, obs_mode):
    if obs_mode == "sensor_data":
        pytest.skip(
            "ManiSkill 3.0.1's sensor_data mode returns its raw Color and PositionSegmentation textures, not the "
            "rgb/depth keys this test reads; PickCube-v1 fails it the same way"
        )
    env = CPUGymWrapper(make(env_id, obs_mode=obs_mode))
    struct = env.base_env.obs_mode_struct
    obs, _ = env.reset()
    assert_isinstance(obs, [np.ndarray, bool, float, int])
    for _ in range(5):
        obs, rew, terminated, truncated, info = env.step(env.action_space.sample())
        assert_isinstance(obs, [np.ndarray, bool, float, int])
        assert_isinstance(rew, float)
        assert_isinstance(terminated, bool)
        assert_isinstance(truncated, bool)
        assert_isinstance(info, [np.ndarray, bool, float, int])
        if obs_mode == "pointcloud":
            points = len(obs["pointcloud"]["xyzw"])
            assert obs["pointcloud"]["xyzw"].shape == (points, 4)
            assert obs["pointcloud"]["rgb"].shape == (points, 3)
            assert obs["pointcloud"]["segmentation"].shape == (points, 1)
            assert obs["pointcloud"]["segmentation"].dtype == np.int16
        else:
            cameras = obs["sensor_data"].keys() if struct.visual.rgb or struct.visual.depth else ()
            for cam in cameras:
                for texture, channels, dtype in (("rgb", 3, np.uint8), ("depth", 1, np.int16)):
                    if getattr(struct.visual, texture):
                        assert obs["sensor_data"][cam][texture].shape == (128, 128, channels)
                        assert obs["sensor_data"][cam][texture].dtype == dtype
                assert obs["sensor_param"][cam]["extrinsic_cv"].shape == (3, 4)
                assert obs["sensor_param"][cam]["intrinsic_cv"].shape == (3, 3)
                assert obs["sensor_param"][cam]["cam2world_gl"].shape == (4, 4)
            if struct.visual.segmentation:
                for cam in obs["sensor_data"]:
                    assert obs["sensor_data"][cam]["segmentation"].shape == (128, 128, 1)
                    assert obs["sensor_data"][cam]["segmentation"].dtype == np.int16
            for texture in ("position", "normal", "albedo"):
                if getattr(struct.visual, texture):
                    assert all(obs["sensor_data"][cam][texture].shape[:2] == (128, 128) for cam in obs["sensor_data"])
        if struct.state:
            assert (obs["state"] if isinstance(obs, dict) else obs).ndim == 1
        if struct.state_dict:
            assert isinstance(obs, dict) and "agent" in obs and "extra" in obs
    env.close()


@pytest.mark.parametrize("env_id, obs_mode", UNWRAPPED_OBS_MODES)
def test_envs_obs_modes_without_cpu_gym_wrapper(env_id, obs_mode):
    env = make(env_id, obs_mode=obs_mode)
    obs, info = env.reset()
    assert_isinstance(obs, torch.Tensor)
    assert_isinstance(info, [torch.Tensor, bool])  # ManiSkill's own "reconfigure" is a bool
    for _ in range(5):
        obs, rew, terminated, truncated, info = env.step(env.action_space.sample())
        assert_isinstance(obs, torch.Tensor)
        assert_isinstance(rew, torch.Tensor)
        assert_isinstance(terminated, torch.Tensor)
        assert_isinstance(truncated, torch.Tensor)
        assert_isinstance(info, torch.Tensor)
        if obs_mode == "rgbd":
            for cam in obs["sensor_data"]:
                assert obs["sensor_data"][cam]["rgb"].shape == (1, 128, 128, 3)
                assert obs["sensor_data"][cam]["depth"].shape == (1, 128, 128, 1)
                assert obs["sensor_data"][cam]["depth"].dtype == torch.int16
                assert obs["sensor_param"][cam]["extrinsic_cv"].shape == (1, 3, 4)
        elif obs_mode == "pointcloud":
            points = obs["pointcloud"]["xyzw"].shape[1]
            assert obs["pointcloud"]["rgb"].shape == (1, points, 3)
            assert obs["pointcloud"]["segmentation"].dtype == torch.int16
        elif obs_mode == "rgb":
            assert all(obs["sensor_data"][cam]["rgb"].shape == (1, 128, 128, 3) for cam in obs["sensor_data"])
        elif obs_mode == "depth+segmentation":
            for cam in obs["sensor_data"]:
                assert obs["sensor_data"][cam]["depth"].shape == (1, 128, 128, 1)
                assert obs["sensor_data"][cam]["segmentation"].shape == (1, 128, 128, 1)
    assert env.unwrapped.tool_name(info["tool_index"]) == "hammer", "the tool's name, through the env's lookup"
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("control_mode", CONTROL_MODES)
def test_env_control_modes(env_id, control_mode):
    """Does not apply: the tasks take the paper's Cartesian velocity actions (3-D or 4-D) and
    drive the arm through one controller, so another control mode is refused, naming it."""
    with pytest.raises(ValueError, match=f"control_mode must be .*, not '{control_mode}'"):
        make(env_id, control_mode=control_mode)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_seeded_reset(env_id):
    env = make(env_id)
    obs, _ = env.reset(seed=2000)
    for _ in range(5):
        env.step(env.action_space.sample())
    new_obs, _ = env.reset(seed=2000)
    assert_obs_equal(obs, new_obs)
    env.reset()
    new_obs, _ = env.reset(seed=2000)
    assert_obs_equal(obs, new_obs)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_seeded_sequence_reset(env_id):
    steps = 17
    env = make(env_id, max_episode_steps=5, enhanced_determinism=True)
    env.reset(seed=2000)
    actions = [env.action_space.sample() for _ in range(steps)]

    def last_obs():
        obs = None
        for action in actions:
            obs, _, _, truncated, _ = env.step(action)
            if truncated:
                obs, _ = env.reset()
        return obs

    first = last_obs()
    env.reset(seed=2000)
    assert_obs_equal(last_obs(), first)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_raise_value_error_for_nan_actions(env_id):
    env = make(env_id)
    env.reset(seed=2000)
    with pytest.raises(ValueError):
        env.step(env.action_space.sample() * np.nan)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_states(env_id):
    env = make(env_id)
    base_env = env.unwrapped
    env.reset(seed=1000)
    for _ in range(5):
        env.step(env.action_space.sample())
    state = base_env.get_state_dict()
    obs = base_env.get_obs()
    for _ in range(50):
        env.step(env.action_space.sample())
    base_env.set_state_dict(state)
    assert_obs_equal(obs, base_env.get_obs())
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("robot_uids", ROBOTS)
def test_robots(env_id, robot_uids):
    """Does not apply: the tasks' velocity controller and gripper heuristic are built for the
    Panda (the tool tasks' own agent), so another robot is refused, naming the one they take."""
    with pytest.raises(ValueError, match=f"robot_uids must be 'atla_tool_panda', not '{robot_uids}'"):
        make(env_id, robot_uids=robot_uids)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_envs_time_limit_typing(env_id):
    env = make(env_id, max_episode_steps=5)
    env.reset()
    for _ in range(5):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert_isinstance(terminated, torch.Tensor)
        assert_isinstance(truncated, torch.Tensor)
    env = make(env_id)  # the registered horizon
    env.reset()
    for _ in range(TASKS[next(t for t, (e, _) in TASKS.items() if e == env_id)][1].horizon + 5):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert_isinstance(terminated, torch.Tensor)
        assert_isinstance(truncated, torch.Tensor)
    env.close()


# --- tests/test_wrappers.py, CPU --------------------------------------------------------------


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_recordepisode_wrapper(env_id, tmp_path):
    env = make(env_id, obs_mode="state", render_mode="rgb_array", max_episode_steps=10)
    env = RecordEpisode(env, output_dir=str(tmp_path), trajectory_name="test_traj_state", info_on_video=True)
    env.reset()
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.close()
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".h5", ".json", ".mp4", ".mp4"], "two episodes"
    assert min(p.stat().st_size for p in tmp_path.glob("*.mp4")) > 10_000


def test_recordepisode_wrapper_render_sensor(tmp_path):
    env = make(PUSH, obs_mode="rgbd", render_mode="sensors", max_episode_steps=10)
    env = RecordEpisode(env, output_dir=str(tmp_path), trajectory_name="test_traj_rgbd", info_on_video=True)
    env.reset()
    for _ in range(20):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.close()
    assert len(list(tmp_path.glob("*.mp4"))) == 2


def test_recordepisode_wrapper_partial_reset(tmp_path):
    env = make(PUSH, obs_mode="state", num_envs=1, render_mode="rgb_array")
    env = RecordEpisode(
        env, output_dir=str(tmp_path), trajectory_name="test_traj", save_trajectory=True, max_steps_per_video=50
    )
    env = ManiSkillVectorEnv(env, max_episode_steps=10)
    env.reset()
    for i in range(20):
        env.step(env.action_space.sample())
        if i == 13:
            env.reset()
    env.close()
    assert list(tmp_path.glob("*.h5")) and list(tmp_path.glob("*.mp4"))
