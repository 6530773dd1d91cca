"""gym_oat's state velocities: the env's appended velocities are the finite differences of its
own agent_pos, agree with MuJoCo's joint velocities, and equal what `with_velocity` computes
from the recorded states (so a dataset copy and the env feed a policy the same numbers)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import gym_oat  # noqa: F401  (registers gym_oat/<Task>-v0)
import oat_envs
from gym_oat.state import velocity_names, with_velocity


def test_velocities_are_mujocos_and_match_the_offline_copy():
    env = gym.make("gym_oat/Stack-v0", obs_type="state", state_velocity=True)
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    names = list(u.agent_pos_names)
    n = len(names)
    vel_names = velocity_names(names)
    assert not [v for v in vel_names if ".q" in v.split(".")[-2]]  # no quaternion velocity
    assert env.observation_space["agent_pos"].shape == (n + len(vel_names),)
    np.testing.assert_array_equal(obs["agent_pos"][n:], 0.0)  # at rest at reset
    expert = oat_envs.make_expert(env)
    raw, wrapped, qvel = [u.agent_pos()], [obs["agent_pos"]], [np.zeros(6)]
    arm = [u.model.joint(x.removesuffix(".pos")).dofadr[0] for x in names[:6]]
    for _ in range(45):
        obs, *_ = env.step(expert(obs))
        raw.append(u.agent_pos())
        wrapped.append(obs["agent_pos"])
        qvel.append(u.data.qvel[arm].copy())
    raw, wrapped, qvel = np.array(raw), np.array(wrapped), np.array(qvel)
    np.testing.assert_array_equal(wrapped[:, :n], raw)  # the state itself is untouched
    np.testing.assert_allclose(with_velocity(raw, names, u.control_dt), wrapped, atol=1e-9)
    # Independent reference: MuJoCo's joint velocities. The finite difference is the mean
    # over the step; at the step's end and start the velocities bracket it.
    fd = wrapped[1:, n : n + 6]
    mid = 0.5 * (qvel[1:] + qvel[:-1])
    assert np.abs(qvel).max() > 0.3  # the arm really moved
    assert np.abs(fd - mid).max() < 0.1 * np.abs(qvel).max()


def test_lerobot_env_config_passes_state_velocity():
    from gym_oat.lerobot_config import OatEnvConfig

    plain = OatEnvConfig(task="Stack-v0", obs_type="state")
    cfg = OatEnvConfig(task="Stack-v0", obs_type="state", state_velocity=True)
    n = plain.features["agent_pos"].shape[0]
    env = gym.make(cfg.gym_id, **cfg.gym_kwargs)
    obs, _ = env.reset(seed=0)
    assert cfg.features["agent_pos"].shape == obs["agent_pos"].shape
    assert obs["agent_pos"].shape[0] == n + len(velocity_names(env.unwrapped.agent_pos_names))


def test_object_offsets_are_the_cubes_minus_the_ee_site_in_mujoco():
    """The appended offsets against MuJoCo's own body and site positions, along an expert's
    grasp: where the expert closes on cube A the offset is the cube's centre seen from the ee,
    a few centimetres, while the absolute positions are tens of centimetres."""
    env = gym.make("gym_oat/Stack-v0", obs_type="state", object_relative=True, hand_state=False)
    obs, _ = env.reset(seed=5)
    u = env.unwrapped
    names = env.get_wrapper_attr("names")
    assert names[-6:] == [f"cube_{c}-ee.{x}" for c in "ab" for x in "xyz"]
    assert env.observation_space["agent_pos"].shape == (len(names),)
    expert = oat_envs.make_expert(env)
    site = u.model.site(u._ee_site).name
    smallest = np.inf
    for _ in range(120):
        for k, cube in enumerate(("cube_a", "cube_b")):
            want = u.data.body(cube).xpos - u.data.site(site).xpos
            got = obs["agent_pos"][len(names) - 6 + 3 * k : len(names) - 3 + 3 * k]
            # xpos is from the last physics step's start (mj_step integrates after the
            # kinematics): it lags the state by one timestep's motion, under a millimetre
            np.testing.assert_allclose(got, want, atol=1e-3)
        smallest = min(smallest, np.linalg.norm(obs["agent_pos"][-6:-3]))
        obs, *_ = env.step(expert(obs))
    assert smallest < 0.25  # the expert's hand came to cube A: the offsets moved


def test_lerobot_env_config_passes_object_relative():
    from gym_oat.lerobot_config import OatEnvConfig

    plain = OatEnvConfig(task="PickPlace-v0", obs_type="state")
    cfg = OatEnvConfig(task="PickPlace-v0", obs_type="state", object_relative=True)
    # the object and the bin: two positions, three offsets each
    assert cfg.features["agent_pos"].shape[0] == plain.features["agent_pos"].shape[0] + 6
    env = gym.make(cfg.gym_id, **cfg.gym_kwargs)
    obs, _ = env.reset(seed=0)
    assert cfg.features["agent_pos"].shape == obs["agent_pos"].shape
