"""benchmarks.il.inspect_demos on episodes built with known idle frames, grasp hold and offsets."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks.il.inspect_demos import summary

REPO = Path(__file__).resolve().parents[2]
NAMES = ["j0.pos", "ee.x", "ee.y", "ee.z"]


def _episode(n: int, idle: range, close_at: int, lift_after: int, offset: float) -> dict:
    """n frames: the wrist target moves 1 mm/frame in x except over `idle`; the hand closes
    at `close_at` and the target rises 2 cm, `lift_after` frames later; ee = target - offset."""
    step = np.ones(n) * 1e-3
    step[list(idle)] = 0.0
    x = np.cumsum(step)
    z = np.full(n, 0.2)
    z[close_at + lift_after :] = 0.22
    target = np.stack([x, np.zeros(n), z], axis=1)
    hand = np.where(np.arange(n) >= close_at, 255.0, 0.0)
    action = np.concatenate([target, np.zeros((n, 6)), hand[:, None]], axis=1)
    ee = target - np.array([offset, 0.0, 0.0])
    state = np.concatenate([np.zeros((n, 1)), ee], axis=1)
    return {"action": action, "observation.state": state}


def test_summary_counts_what_the_episodes_were_built_with():
    # episode 0: 100 frames, 20 idle (frames 40..59); episode 1: 50 frames, 5 idle.
    e0 = _episode(100, range(40, 60), close_at=40, lift_after=30, offset=0.01)
    e1 = _episode(50, range(10, 15), close_at=20, lift_after=12, offset=0.03)
    d = {k: np.concatenate([e0[k], e1[k]]) for k in e0}
    d["episode_index"] = np.r_[np.zeros(100, int), np.ones(50, int)]
    d["observation.environment_state"] = np.zeros((150, 14))
    d["human.valid"] = np.r_[np.ones(140), np.zeros(10)]
    s = summary(d, NAMES)
    assert s["episodes"] == 2 and s["frames"] == 150
    # The idle steps: 25 built in, of 150 frames (an episode's first frame is never idle).
    assert s["idle_frames_pc"] == pytest.approx(100 * 25 / 150, abs=0.05)
    # Relative x offsets: 100 frames at 10 mm, 50 at 30 mm -> std of that mixture.
    rel = np.r_[np.full(100, 10.0), np.full(50, 30.0)]
    assert s["rel_action_std_mm"][0] == pytest.approx(rel.std(), abs=0.05)
    assert s["rel_action_std_mm"][1:] == [0.0, 0.0]
    assert s["close_commands_per_episode"] == [1, 1]
    assert s["frames_close_to_lift_median"] == pytest.approx(np.median([30, 12]))
    assert s["hand_lost_frames_pc"] == pytest.approx(100 * 10 / 150, abs=0.05)
    assert s["first_frame_hand"] == [0.0]


def test_not_a_dataset_is_one_clear_line(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "benchmarks.il.inspect_demos", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode != 0
    assert r.stderr.strip().splitlines()[-1].startswith("inspect_demos: ")
    assert "LeRobot dataset folder" in r.stderr


def test_grasp_offsets_read_the_tcp_against_the_object_in_the_grasp_frame():
    """Two frames of a real ur5e_2f85 env in two poses: the env's own grasp centre
    (`tcp_position`) with cube A placed at a known offset from it along the gripper's axes
    (closing line = the grasp frame's y); the offsets come back from the recorded ee pose."""
    import mink

    import oat_envs
    from benchmarks.il.inspect_demos import grasp_offsets

    env = oat_envs.make("Stack", obs_type="state")
    u = env.unwrapped
    names = u.agent_pos_names
    g = oat_envs.ROBOTS["ur5e_2f85"].grasp
    r_grasp_ee = mink.SO3.exp(np.asarray(g.grasp_rotvec, float)).as_matrix()
    rng = np.random.default_rng(3)
    states, envs, want = [], [], []
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        for _ in range(5):  # move the arm somewhere else than home
            obs, *_ = env.step(env.action_space.sample())
        p, rot = u.ee_pose()
        off = rng.uniform(-0.02, 0.02, 3)  # [along, across, height] of tcp − cube [m]
        cube = u.tcp_position() - (rot @ r_grasp_ee.T) @ off
        states.append(obs["agent_pos"])
        envs.append(np.r_[cube, 1.0, 0, 0, 0, np.zeros(7)])
        want.append(1000 * off)
    env.close()
    d = {
        "observation.state": np.array(states),
        "observation.environment_state": np.array(envs),
        "episode_index": np.array([0, 1]),
    }
    got = grasp_offsets(d, names, "ur5e_2f85", closed=np.array([True, True]))
    np.testing.assert_allclose(got, np.array(want), atol=0.01)  # [mm]
