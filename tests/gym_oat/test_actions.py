"""gym_oat's action modes: a relative action is the absolute one minus the current ee position."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gym_oat  # noqa: F401  (registers gym_oat/<Task>-v0)
import oat_envs
from gym_oat.actions import to_relative
from gym_oat.state import ee_position_index


def test_relative_actions_replay_the_absolute_rollout():
    """The expert's absolute actions, converted with `to_relative` from the observation they
    were taken in, drive the relative-mode env through the same states (same physics)."""
    absolute = gym.make("gym_oat/Stack-v0", action_mode="absolute")
    relative = gym.make("gym_oat/Stack-v0", action_mode="relative")
    index = ee_position_index(absolute.unwrapped.agent_pos_names)
    expert = oat_envs.make_expert(absolute)
    obs_a, _ = absolute.reset(seed=3)
    obs_r, _ = relative.reset(seed=3)
    for _ in range(60):
        a = expert(obs_a)
        rel = to_relative(a, obs_a["agent_pos"], index)
        assert np.abs(rel[:3]).max() < 0.1  # an offset, not a position in the workspace
        obs_a, *_ = absolute.step(a)
        obs_r, *_ = relative.step(rel)
        # float32 rounding of the offset is the only difference between the two actions
        np.testing.assert_allclose(obs_r["agent_pos"], obs_a["agent_pos"], atol=1e-4)
    assert np.linalg.norm(obs_a["agent_pos"][index] - absolute.unwrapped.ee_pose()[0]) < 1e-9


def test_a_zero_offset_holds_the_arm():
    env = gym.make("gym_oat/Stack-v0", action_mode="relative")
    obs, _ = env.reset(seed=0)
    index = ee_position_index(env.unwrapped.agent_pos_names)
    start = obs["agent_pos"][index].copy()
    _, rot = env.unwrapped.ee_pose()
    action = np.concatenate([np.zeros(3), rot[:, 0], rot[:, 1], [0.0]]).astype(np.float32)
    for _ in range(30):
        obs, *_ = env.step(action)
    assert np.linalg.norm(obs["agent_pos"][index] - start) < 5e-3


def test_unknown_action_mode_lists_the_valid_ones():
    with pytest.raises(ValueError, match="absolute"):
        gym.make("gym_oat/Stack-v0", action_mode="delta")


def test_lerobot_env_config_passes_the_action_mode():
    """`lerobot-eval --env.action_mode=relative` reaches the env that lerobot builds."""
    from gym_oat.actions import RelativePosition
    from gym_oat.lerobot_config import OatEnvConfig

    cfg = OatEnvConfig(task="Stack-v0", obs_type="state", action_mode="relative")
    env = gym.make(cfg.gym_id, **cfg.gym_kwargs)
    wrapped = env
    while not isinstance(wrapped, RelativePosition) and hasattr(wrapped, "env"):
        wrapped = wrapped.env
    assert isinstance(wrapped, RelativePosition)
    assert env.unwrapped.task_description == wrapped.task_description


@pytest.mark.parametrize("task", [e.name for e in oat_envs.TASKS.with_arms(2).values()])
def test_two_arm_relative_actions_replay_the_absolute_rollout(task):
    """Two arms: each arm's block is relative to its own end effector; the expert's absolute
    actions converted per arm drive the relative-mode env through the same states."""
    from gym_oat.actions import ee_pos_slices

    absolute = gym.make(f"gym_oat/{task}-v0", action_mode="absolute")
    relative = gym.make(f"gym_oat/{task}-v0", action_mode="relative")
    u = absolute.unwrapped
    assert len(u.layout.arms) == 2 and type(u).__name__ == "BimanualEnv"
    arms = u.layout.arm_names
    index = ee_position_index(u.agent_pos_names, arms)
    positions = ee_pos_slices(u.layout)
    assert [u.layout.names[s][0] for s in positions] == ["arm0.wrist_x", "arm1.wrist_x"]
    expert = oat_envs.make_expert(absolute)
    obs_a, _ = absolute.reset(seed=2)
    obs_r, _ = relative.reset(seed=2)
    for _ in range(40):
        a = expert(obs_a)
        rel = to_relative(a, obs_a["agent_pos"], index, positions)
        for arm, s in enumerate(positions):  # an offset from that arm's own ee position
            np.testing.assert_allclose(rel[s], a[s] - u.ee_pose(arm)[0], atol=1e-5)
        obs_a, *_ = absolute.step(a)
        obs_r, *_ = relative.step(rel)
        np.testing.assert_allclose(obs_r["agent_pos"], obs_a["agent_pos"], atol=1e-4)


def test_lerobot_env_config_builds_the_two_arm_envs():
    """`--env.task=Handover-v0` with the config's defaults: the two-arm env, its cameras and
    both arms' action and state (what a policy trained on a two-hand dataset needs)."""
    from gym_oat.lerobot_config import OatEnvConfig

    cfg = OatEnvConfig(task="Handover-v0", camera_height=48, camera_width=64)
    env = gym.make(cfg.gym_id, **cfg.gym_kwargs)
    u = env.unwrapped
    assert u.bimanual.name == "bimanual_ur5e_2f85"
    spec = u.bimanual.arms[0].robot
    per_arm = 9 + len(spec.hand_actuator_names)
    assert cfg.features["action"].shape == (2 * per_arm,)
    assert cfg.features["agent_pos"].shape == (len(u.agent_pos_names),)
    cams = {k.split("/", 1)[1] for k in cfg.features if k.startswith("pixels/")}
    assert cams == {"front", "arm0_wrist", "arm1_wrist"}
    assert cfg.features_map["pixels/arm1_wrist"] == "observation.images.arm1_wrist"
    assert cfg.features["pixels/front"].shape == (48, 64, 3)
    env.close()
