"""Environment contract: check_env, determinism, random-action stability, bad input, rewards."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import oat_envs

ROBOT_NAMES = tuple(oat_envs.ROBOTS)
TASK_NAMES = tuple(oat_envs.TASKS.with_arms(1))  # two-arm tasks: test_bimanual.py
COMBOS = [(t, r) for t in TASK_NAMES for r in ROBOT_NAMES]


def test_registered_ids_and_horizons() -> None:
    for name, env_id in oat_envs.ENV_IDS.items():
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == round(oat_envs.TASKS[name].horizon_s * 30)
    assert set(oat_envs.ENV_IDS.values()) == {
        "oat_envs/PickPlace-v0",
        "oat_envs/TakeKnife-v0",
        "oat_envs/Stack-v0",
        "oat_envs/Handover-v0",
        "oat_envs/LiftBox-v0",
    }


@pytest.mark.parametrize(("task", "robot"), COMBOS)
def test_check_env(task: str, robot: str, env_cache) -> None:
    env = env_cache(task, robot)
    check_env(env.unwrapped, skip_render_check=True)
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    assert obs["agent_pos"].shape == (len(u.agent_pos_names),)
    assert obs["environment_state"].shape == (len(u.environment_state_names),)
    assert abs(u.control_dt - 1 / 30) < 1e-12
    assert isinstance(u.task_description, str) and len(u.task_description) > 10


@pytest.mark.parametrize(("task", "robot"), COMBOS)
def test_random_actions_one_second_no_warnings(task: str, robot: str, env_cache) -> None:
    """1 s of random (valid) actions: zero MuJoCo warnings, finite state, reward = sum."""
    env = env_cache(task, robot)
    u = env.unwrapped
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    pos0, rot0 = u.ee_pose()
    lo, hi = np.asarray(u.layout.hand_low), np.asarray(u.layout.hand_high)
    for _ in range(30):
        # Random wrist targets around the workspace (some unreachable) and random rotations.
        pos = pos0 + rng.uniform(-0.3, 0.3, 3)
        q = rng.normal(size=4)
        rot = np.zeros(9)
        import mujoco

        mujoco.mju_quat2Mat(rot, q / np.linalg.norm(q))
        action = u.layout.pack(pos, rot.reshape(3, 3), rng.uniform(lo, hi))
        obs, reward, terminated, truncated, info = env.step(action)
        terms = sum(info[k] for k in u.reward_term_names)
        assert reward == pytest.approx(float(info["is_success"]) + terms, abs=1e-9)
        assert np.all(np.isfinite(obs["agent_pos"])) and np.all(np.isfinite(reward))
        for k in ("ik_position_error", "ik_rotation_error", "ik_reachable"):
            assert k in info
    assert u.data.warning.number.sum() == 0, u.data.warning.number
    assert np.all(np.isfinite(u.data.qpos)) and np.all(np.isfinite(u.data.qvel))
    # 3 settling control steps at reset + 30 steps of 1/30 s, whatever the robot's substeps
    assert u.data.time == pytest.approx((30 + 3) / 30)


@pytest.mark.parametrize("robot", ROBOT_NAMES)
def test_same_seed_same_rollout(robot: str, env_cache) -> None:
    env = env_cache("Stack", robot)

    def rollout(seed: int) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        ex = oat_envs.make_expert(env)
        out = [obs["environment_state"]]
        for _ in range(40):
            obs, *_ = env.step(ex(obs))
            out.append(np.concatenate([obs["agent_pos"], obs["environment_state"]]))
        return np.concatenate(out)

    a, b, c = rollout(3), rollout(3), rollout(4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.01


def test_unseeded_placements_differ_and_stay_in_regions(env_cache) -> None:
    env = env_cache("PickPlace", "ur5e_2f85")
    u = env.unwrapped
    starts = []
    for seed in range(8):
        env.reset(seed=seed)
        p, _ = u.object_pose("object")
        starts.append(p)
        s = u.task.sampler_obj
        assert s.x_range[0] <= p[0] <= s.x_range[1] and s.y_range[0] <= p[1] <= s.y_range[1]
        assert not u.task.in_bin(u)
    assert np.std(np.array(starts)[:, :2], axis=0).min() > 0.01


def test_bad_input(env_cache) -> None:
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    good = u.layout.pack(*u.ee_pose(), [0.0])
    with pytest.raises(ValueError, match="wrist_x"):
        env.step(good[:-1])
    bad = good.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        env.step(bad)
    degenerate = good.copy()
    degenerate[6:9] = degenerate[3:6] * 2.0  # second column parallel to the first
    with pytest.raises(ValueError, match="degenerate"):
        env.step(degenerate)
    zero = good.copy()
    zero[3:6] = 0.0
    with pytest.raises(ValueError, match="degenerate"):
        env.step(zero)
    with pytest.raises(ValueError, match="valid robots"):
        gym.make("oat_envs/Stack-v0", robot="ur10_allegro")
    with pytest.raises(ValueError, match="valid tasks"):
        oat_envs.make("Pour")
    with pytest.raises(ValueError, match="valid tasks"):
        oat_envs.make_task("Pour")
    with pytest.raises(ValueError, match="valid"):
        gym.make("oat_envs/Stack-v0", obs_type="rgb")
    with pytest.raises(ValueError, match="valid"):
        gym.make("oat_envs/Stack-v0", cameras=("top",))


def test_pixels_and_render(env_cache) -> None:
    env = env_cache("TakeKnife", "ur5e_2f85", obs_type="pixels_agent_pos", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    assert set(obs["pixels"]) == {"front", "wrist"}
    for img in obs["pixels"].values():
        assert img.shape == (u.camera_height, u.camera_width, 3) and img.dtype == np.uint8
        assert img.std() > 5.0  # not a blank frame
    frame = env.render()
    np.testing.assert_array_equal(frame, obs["pixels"]["front"])
    assert env.observation_space.contains(obs)


def test_agent_pos_layout(env_cache) -> None:
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    names = u.agent_pos_names
    pos, rot = u.ee_pose()
    i = names.index("ee.x")
    np.testing.assert_allclose(obs["agent_pos"][i : i + 3], pos)
    q = obs["agent_pos"][i + 3 : i + 7]
    assert abs(np.linalg.norm(q) - 1.0) < 1e-9
    j = names.index("shoulder_pan_joint.pos")
    np.testing.assert_allclose(obs["agent_pos"][j], u.data.qpos[u.model.joint(0).qposadr[0]])
    k = u.environment_state_names.index("cube_a.z")
    assert obs["environment_state"][k] == pytest.approx(0.02, abs=2e-3)
