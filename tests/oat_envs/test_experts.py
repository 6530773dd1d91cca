"""Scripted experts: success over seeds (a few here; 20 in benchmarks/bench_envs.py) and
smoothness of the commanded wrist motion (a human imitates it)."""

from __future__ import annotations

import mink
import numpy as np
import pytest

import oat_envs
from oat_envs.tasks.expert import MAX_ANGULAR_SPEED, MAX_SPEED

TASK_NAMES = tuple(oat_envs.TASKS.with_arms(1))  # two-arm tasks: test_bimanual.py
ROBOT_NAMES = tuple(oat_envs.ROBOTS)


def run_expert(env, seed: int) -> tuple[bool, np.ndarray]:
    """One episode; returns (success, commanded actions (T, n))."""
    obs, _ = env.reset(seed=seed)
    expert = oat_envs.make_expert(env)
    actions = []
    for _ in range(env.spec.max_episode_steps):
        a = expert(obs)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if info["is_success"]:
            return True, np.array(actions)
    return False, np.array(actions)


#: seeds per robot in the test and the least success (20-seed rates: benchmarks/bench_envs.py)
EXPERT_CHECK = {"ur5e_2f85": (5, 0.8)}
DEFAULT_CHECK = (3, 2 / 3)


#: (robot, task) pairs whose expert is known to fall short, and why (strict: the mark fails once
#: the expert succeeds, so it cannot go stale)
EXPERT_KNOWN: dict[tuple[str, str], str] = {}  # none since the knife expert's other-yaw retry


def _cases() -> list:
    out = []
    for task in TASK_NAMES:
        for robot in ROBOT_NAMES:
            why = EXPERT_KNOWN.get((robot, task))
            marks = [pytest.mark.xfail(reason=why, strict=True)] if why else []
            out.append(pytest.param(task, robot, marks=marks, id=f"{task}-{robot}"))
    return out


@pytest.mark.parametrize(("task", "robot"), _cases())
def test_expert_solves_task(task: str, robot: str, env_cache) -> None:
    """Every robot in oat_envs.ROBOTS: the scripted expert solves every task."""
    env = env_cache(task, robot)
    seeds, least = EXPERT_CHECK.get(robot, DEFAULT_CHECK)
    results = [run_expert(env, seed)[0] for seed in range(100, 100 + seeds)]
    assert np.mean(results) >= least, results


def test_expert_motion_is_smooth_and_turns_to_the_knife(env_cache) -> None:
    env = env_cache("TakeKnife", "ur5e_2f85")
    u = env.unwrapped
    ok, actions = run_expert(env, seed=11)
    assert ok
    dt = u.control_dt
    pos = actions[:, :3].astype(float)
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / dt
    assert speed.max() <= MAX_SPEED * 1.001 + 1e-6
    rots = [u.layout.unpack(a)[1] for a in actions]
    ang = [
        np.linalg.norm(mink.SO3.from_matrix(r0.T @ r1).log()) / dt
        for r0, r1 in zip(rots[:-1], rots[1:], strict=True)
    ]
    assert max(ang) <= MAX_ANGULAR_SPEED * 1.01
    # At the grasp the closing line (ee y) is across the knife (perpendicular to its axis).
    _, q = u.object_pose("knife")
    import mujoco

    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    knife_axis = mat.reshape(3, 3)[:, 0]
    _, r = u.ee_pose()
    assert abs(r[:, 1] @ knife_axis) < np.sin(np.deg2rad(10))
    assert abs(r[:, 2] @ np.array([0, 0, -1.0])) > np.cos(np.deg2rad(10))


def test_expert_reset_replans(env_cache) -> None:
    env = env_cache("Stack", "ur5e_2f85")
    obs, _ = env.reset(seed=1)
    expert = oat_envs.make_expert(env)
    for _ in range(5):
        obs, *_ = env.step(expert(obs))
    plan1 = [p.name for p in expert.phases]
    obs, _ = env.reset(seed=2)
    expert.reset()
    a = expert(obs)
    assert expert.phases and [p.name for p in expert.phases] == plan1
    pos, _ = env.unwrapped.ee_pose()
    assert np.linalg.norm(a[:3] - pos) <= MAX_SPEED * env.unwrapped.control_dt + 1e-3


def test_expert_tries_again_after_the_object_is_lost(env_cache) -> None:
    """An object knocked out of the hand mid-carry: the expert (and so every simulated
    operator that follows its plan) goes back for it instead of carrying nothing to the bin."""
    env = env_cache("PickPlace", "ur5e_2f85")
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    expert = oat_envs.make_expert(env)
    start, quat = u.object_pose("object")
    dropped = False
    for _ in range(env.spec.max_episode_steps):
        obs, _, _, _, info = env.step(expert(obs))
        if not dropped and expert.phase_name == "carry":
            u.set_object_pose("object", start, quat)  # back on the table, out of the hand
            dropped = True
        if info["is_success"]:
            break
    assert dropped and expert.retries == 1
    assert info["is_success"]
    assert u.task.in_bin(u)


def test_knife_expert_turns_the_other_way_when_its_descent_is_held_up(env_cache) -> None:
    """Allegro, TakeKnife seed 18: at the first grasp yaw the arm's wrist comes down onto the
    table plane and the IK holds the hand ~6 cm above the handle. The expert sees the hand
    still high when the close would begin and tries the other yaw (it closed in the air
    before, for the rest of the episode); the knife then comes up by its handle."""
    env = env_cache("TakeKnife", "ur5e_allegro")
    obs, _ = env.reset(seed=18)
    u = env.unwrapped
    expert = oat_envs.make_expert(env)
    z_at_retry = None
    for _ in range(env.spec.max_episode_steps):
        obs, _, _, _, info = env.step(expert(obs))
        if z_at_retry is None and expert.retries == 1:
            z_at_retry = float(u.tcp_position()[2])
        if info["is_success"]:
            break
    assert z_at_retry is not None and z_at_retry > 0.05  # held up far above the handle
    assert info["is_success"] and u.task.held_by_handle(u)
