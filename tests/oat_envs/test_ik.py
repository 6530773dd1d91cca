"""mink IK: tracking of random reachable targets, and unreachable targets flagged."""

from __future__ import annotations

import mink
import numpy as np
import pytest

import oat_envs
from oat_envs.tasks.expert import topdown_rotation


def _rot_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(mink.SO3.from_matrix(a.T @ b).log()))


@pytest.mark.parametrize("robot", ["ur5e_2f85", "jaco_three_finger"])
def test_ik_tracks_random_reachable_targets(robot: str, env_cache) -> None:
    """Hold random targets in the workspace: the simulated ee ends <= 2 mm and <= 1 deg off."""
    env = env_cache("Stack", robot)
    u = env.unwrapped
    rng = np.random.default_rng(7)
    hand = np.asarray(u.robot.grasp.open_ctrl)
    worst_p = worst_r = 0.0
    for _ in range(4):
        env.reset(seed=0)
        pos = np.array([rng.uniform(0.35, 0.6), rng.uniform(-0.2, 0.2), rng.uniform(0.2, 0.4)])
        yaw = rng.uniform(-np.pi, 0.0)
        tilt = rng.uniform(-0.4, 0.4)
        rot = topdown_rotation(yaw, tilt)
        action = u.layout.pack(pos, rot, hand)
        for _ in range(75):  # 2.5 s
            _, _, _, _, info = env.step(action)
        p, r = u.ee_pose()
        worst_p = max(worst_p, float(np.linalg.norm(p - pos)))
        worst_r = max(worst_r, _rot_err(r, rot))
        assert info["ik_reachable"]
        assert info["ik_position_error"] < 1e-3
    assert worst_p <= 0.002, worst_p
    assert np.rad2deg(worst_r) <= 1.0, np.rad2deg(worst_r)


def test_unreachable_target_is_approached_and_flagged(env_cache) -> None:
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    rot = topdown_rotation(-np.pi / 2)
    target = np.array([1.0, 0.0, 1.1])  # the action box's far top edge, beyond the 0.85 m reach
    far = u.layout.pack(target, rot, [0.0])
    start = np.linalg.norm(u.ee_pose()[0] - target)
    for _ in range(60):
        obs, _, _, _, info = env.step(far)
    assert not info["ik_reachable"]
    assert info["ik_position_error"] > 0.4
    assert np.all(np.isfinite(obs["agent_pos"]))
    p, _ = u.ee_pose()
    assert start - np.linalg.norm(p - target) > 0.2  # it went as far as it could
    below = u.layout.pack(np.array([0.5, 0.0, -0.2]), rot, [0.0])  # under the table
    for _ in range(45):
        _, _, _, _, info = env.step(below)
    assert not info["ik_reachable"]
    assert u.data.warning.number.sum() == 0
    # The rigid hand base stays above the table (collision avoidance in the IK).
    p, r = u.ee_pose()
    assert p[2] > 0.0


@pytest.mark.parametrize("robot", tuple(oat_envs.ROBOTS))
def test_assembled_qp_step_equals_minks_solve_ik(robot: str, env_cache) -> None:
    """Our QP assembly gives mink's `solve_ik` step (same tasks and limits) at random states,
    including states where the table-plane rows are active."""
    u = env_cache("Stack", robot).unwrapped
    u.reset(seed=0)
    ik = u.ik
    rng = np.random.default_rng(0)
    table_rows = 0
    for _ in range(60):
        q = ik.home_arm_q + rng.normal(0.0, 0.6, ik.home_arm_q.shape)
        ik.configuration.update(np.clip(q, 0.99 * ik._q_low, 0.99 * ik._q_high))
        pos = rng.uniform([0.2, -0.5, -0.05], [0.8, 0.5, 0.6])
        rot = mink.SO3.exp(rng.normal(0.0, 1.5, 3))
        ik.frame_task.set_target(mink.SE3.from_rotation_and_translation(rot, pos))
        rows = ik.table_limit.compute_qp_inequalities(ik.configuration, 1 / 120)
        table_rows += 0 if rows.inactive else rows.G.shape[0]
        np.testing.assert_allclose(ik.qp_step(1 / 120), ik.mink_qp_step(1 / 120), atol=1e-9)
    assert table_rows > 10  # the table constraint was exercised
    assert ik.failed_solves == 0
