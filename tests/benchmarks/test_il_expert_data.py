"""The clean-data control of the IL recipe: `collect --interface expert` records the scripted
expert driving the env directly, and `benchmarks.il.prepare.training_copy` turns a recording
into what a policy trains on (relative actions, state + velocities) in sync with what
`gym_oat/<Task>-v0` shows the policy at evaluation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

import gym_oat  # noqa: F401  (registers gym_oat/<Task>-v0)
import oat_envs

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}


@pytest.fixture(scope="module")
def expert_dataset(tmp_path_factory) -> tuple[Path, int]:
    root = tmp_path_factory.mktemp("expert") / "stack_expert"
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", "--task", "stack"]
    cmd += ["--interface", "expert", "--episodes", "1", "--seed", "7", "--root", str(root)]
    cmd += ["--cameras", "front", "--camera-size", "32x32"]
    r = subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = [json.loads(x) for x in (root / "oat_episodes.jsonl").read_text().splitlines()]
    assert [(e["seed"], e["kept"], e["success"]) for e in rows] == [(7, True, True)]
    return root, 7


def _columns(root: Path) -> dict[str, np.ndarray]:
    hf = LeRobotDataset("local/x", root=root, video_backend="pyav").hf_dataset
    hf = hf.with_format("numpy")
    keys = ("observation.state", "observation.environment_state", "action", "episode_index")
    keys += ("human.valid",)
    return {k: np.asarray(hf[k]) for k in keys if k in hf.column_names}


@pytest.mark.xdist_group("il_expert_dataset")
def test_expert_interface_records_the_experts_own_actions(expert_dataset):
    root, seed = expert_dataset
    cols = _columns(root)
    # Reference: the scripted expert driving a fresh env from the same seed, no collect.
    env = gym.make("oat_envs/Stack-v0", obs_type="state")
    obs, _ = env.reset(seed=seed)
    expert = oat_envs.make_expert(env)
    want, success = [], False
    for _ in range(len(cols["action"])):
        a = expert(obs)
        want.append(a)
        obs, _, term, trunc, info = env.step(a)
        success |= bool(info["is_success"])
    np.testing.assert_allclose(cols["action"], np.array(want), atol=1e-6)
    assert success
    assert not cols["human.valid"].any()  # no person, no hand: no human signal
    settings = json.loads((root / "oat_settings.json").read_text())
    assert settings["sessions"][-1]["interface"] == "expert"


@pytest.mark.xdist_group("il_expert_dataset")
def test_training_copy_matches_what_gym_oat_shows_the_policy(expert_dataset, tmp_path):
    from benchmarks.il.prepare import training_copy
    from gym_oat.state import ee_position_index

    root, seed = expert_dataset
    copy = training_copy(
        root,
        tmp_path / "copy",
        "local/copy",
        relative=True,
        velocity=True,
        hand_state=False,
        object_relative=True,
    )
    raw, out = _columns(root), _columns(copy)
    raw_names = json.loads((root / "meta" / "info.json").read_text())["features"][
        "observation.state"
    ]["names"]
    names = json.loads((copy / "meta" / "info.json").read_text())["features"]["observation.state"][
        "names"
    ]
    # The policy's state: the recorded one without the 2F-85's two driver joints, then the
    # velocities of the kept elements but the ee quaternion, then the cubes minus the ee.
    gripper = {"gripper/right_driver_joint.pos", "gripper/left_driver_joint.pos"}
    kept = [x for x in raw_names if x not in gripper]
    assert gripper <= set(raw_names) and not gripper & {x.removesuffix(".vel") for x in names}
    assert names[: len(kept)] == kept
    offsets = [f"cube_{c}-ee.{x}" for c in "ab" for x in "xyz"]
    assert names[len(kept) :] == [f"{x}.vel" for x in kept if ".q" not in x[2:]] + offsets
    cols = [raw_names.index(x) for x in kept]
    np.testing.assert_array_equal(
        out["observation.state"][:, : len(kept)], raw["observation.state"][:, cols]
    )
    ee = ee_position_index(raw_names)
    np.testing.assert_allclose(
        out["action"][:, :3], raw["action"][:, :3] - raw["observation.state"][:, ee], atol=1e-6
    )
    env_names = json.loads((root / "meta" / "info.json").read_text())["features"][
        "observation.environment_state"
    ]["names"]
    cube_a = [env_names.index(f"cube_a.{x}") for x in "xyz"]
    np.testing.assert_allclose(
        out["observation.state"][:, -6:-3],
        raw["observation.environment_state"][:, cube_a] - raw["observation.state"][:, ee],
        atol=1e-6,
    )
    # Replaying the recorded actions in the env a policy is evaluated in (relative actions,
    # state velocities, no hand state, object offsets) reproduces the copy's states,
    # velocities and offsets included, frame by frame.
    env = gym.make(
        "gym_oat/Stack-v0",
        obs_type="state",
        action_mode="relative",
        state_velocity=True,
        hand_state=False,
        object_relative=True,
    )
    assert env.observation_space["agent_pos"].shape == (len(names),)
    obs, _ = env.reset(seed=seed)
    err = []
    for state, action in zip(out["observation.state"], out["action"], strict=True):
        err.append(np.abs(obs["agent_pos"] - state).max())
        obs, *_ = env.step(action)
    assert max(err) < 2e-3, f"max deviation {max(err):.2e}"
    assert np.abs(out["observation.state"][:, len(kept) :]).max() > 0.1  # velocities not zero


@pytest.mark.xdist_group("il_expert_dataset")
def test_hand_noise_touches_only_the_hand_joints(expert_dataset, tmp_path):
    from benchmarks.il.prepare import training_copy

    root, _ = expert_dataset
    copy = training_copy(root, tmp_path / "noisy", "local/noisy", relative=True, hand_noise=0.1)
    raw, out = _columns(root), _columns(copy)
    names = json.loads((root / "meta" / "info.json").read_text())["features"]["observation.state"][
        "names"
    ]
    hand = [
        names.index("gripper/right_driver_joint.pos"),
        names.index("gripper/left_driver_joint.pos"),
    ]
    rest = [i for i in range(len(names)) if i not in hand]
    np.testing.assert_array_equal(
        out["observation.state"][:, rest], raw["observation.state"][:, rest]
    )
    noise = out["observation.state"][:, hand] - raw["observation.state"][:, hand]
    assert noise.size > 300 and abs(noise.mean()) < 0.02 and 0.09 < noise.std() < 0.11
    # the actions are the noiseless relative ones (they never read the hand's state)
    ee = [names.index(x) for x in ("ee.x", "ee.y", "ee.z")]
    want = raw["action"][:, :3] - raw["observation.state"][:, ee]
    np.testing.assert_allclose(out["action"][:, :3], want, atol=1e-6)
    with pytest.raises(ValueError, match="needs hand_state"):
        training_copy(root, tmp_path / "x", "local/x", hand_state=False, hand_noise=0.1)


@pytest.mark.xdist_group("il_expert_dataset")
def test_smoothed_copy_is_a_centred_moving_average_of_the_wrist_only(expert_dataset, tmp_path):
    from benchmarks.il.prepare import training_copy

    root, _ = expert_dataset
    copy = training_copy(root, tmp_path / "smooth", "local/smooth", relative=False, smooth=9)
    raw, out = _columns(root), _columns(copy)
    for e in np.unique(raw["episode_index"]):
        a, b = raw["action"][raw["episode_index"] == e], out["action"][out["episode_index"] == e]
        for k in range(9):  # interior frames: numpy's own 9-tap box filter
            want = np.convolve(a[:, k].astype(float), np.ones(9) / 9, mode="valid")
            np.testing.assert_allclose(b[4:-4, k], want, atol=1e-6)
        np.testing.assert_allclose(b[[0, -1], :9], a[[0, -1], :9], atol=1e-6)  # ends kept
        np.testing.assert_array_equal(b[:, 9:], a[:, 9:])  # the hand command untouched
    np.testing.assert_array_equal(out["observation.state"], raw["observation.state"])
    with pytest.raises(ValueError, match="odd"):
        training_copy(root, tmp_path / "x", "local/x", smooth=4)


@pytest.mark.xdist_group("il_expert_dataset")
def test_step_cost_times_lerobots_reader_per_chunk(expert_dataset, tmp_path):
    """`benchmarks.il.step_cost --dataset` as a user runs it: one row per chunk size, and a
    longer chunk reads more frames per sample, so it never costs less than a much shorter one."""
    root, _ = expert_dataset
    cmd = [sys.executable, "-m", "benchmarks.il.step_cost", "--dataset", str(root)]
    r = subprocess.run(
        [*cmd, "--chunks", "1,160", "--samples", "16", "--rounds", "2"],
        cwd=REPO, env=ENV, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [
        x.split("|")
        for x in r.stdout.splitlines()
        if x.startswith("| 1 |") or x.startswith("| 160 |")
    ]
    assert [int(x[1]) for x in rows] == [1, 160]
    ms = [float(x[2]) for x in rows]
    assert 0 < ms[0] < ms[1]
    bad = subprocess.run(
        [sys.executable, "-m", "benchmarks.il.step_cost", "--dataset", str(tmp_path)],
        cwd=REPO, env=ENV, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert bad.returncode != 0 and bad.stderr.strip().splitlines()[-1].startswith("step_cost: no")
