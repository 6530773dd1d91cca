"""Success predicates, tested by placing objects directly (true and false cases)."""

from __future__ import annotations

import numpy as np
import pytest

from oat_envs.tasks.base import yaw_quat
from oat_envs.tasks.pick_place import BIN_FLOOR, OBJECT_HALF
from oat_envs.tasks.stack import CUBE_A_HALF, CUBE_B_HALF
from oat_envs.tasks.take_knife import HANDLE_HALF, HOLD_STEPS


def _hold(env, steps: int) -> dict:
    """Keep the robot still for `steps` control steps; return the last info."""
    u = env.unwrapped
    action = u.layout.pack(*u.ee_pose(), np.asarray(u.robot.grasp.open_ctrl))
    info = {}
    for _ in range(steps):
        _, _, _, _, info = env.step(action)
    return info


def test_stack_predicate(env_cache) -> None:
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    pb, _ = u.object_pose("cube_b")
    u.set_object_pose("cube_a", pb + [0.004, -0.003, CUBE_A_HALF + CUBE_B_HALF], yaw_quat(0.3))
    info = _hold(env, 8)
    assert info["is_success"]
    assert u.task.a_on_b(u)
    # A beside B: not stacked.
    env.reset(seed=0)
    pb, _ = u.object_pose("cube_b")
    u.set_object_pose("cube_a", pb + [0.08, 0.0, CUBE_A_HALF - CUBE_B_HALF], yaw_quat(0.0))
    info = _hold(env, 8)
    assert not info["is_success"] and not u.task.a_on_b(u)
    # A hovering 5 cm above B (falling): not yet resting on B on the first steps.
    env.reset(seed=0)
    pb, _ = u.object_pose("cube_b")
    u.set_object_pose("cube_a", pb + [0.0, 0.0, 0.10], yaw_quat(0.0))
    info = _hold(env, 1)
    assert not info["is_success"]


def test_pick_place_predicate(env_cache) -> None:
    env = env_cache("PickPlace", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    b = u.task.bin_position(u)
    u.set_object_pose("object", b + [0.02, -0.01, 2 * BIN_FLOOR + OBJECT_HALF], yaw_quat(0.2))
    info = _hold(env, 5)
    assert info["is_success"] and u.task.in_bin(u)
    env.reset(seed=0)
    b = u.task.bin_position(u)
    u.set_object_pose("object", b + [0.0, -0.15, OBJECT_HALF], yaw_quat(0.0))  # beside it
    info = _hold(env, 5)
    assert not info["is_success"] and not u.task.in_bin(u)
    # Dense terms are bounded and the place term peaks with the object in the bin.
    assert 0.0 <= info["reward_place"] < 0.2 and 0.0 <= info["reward_reach"] <= 0.1


def test_take_knife_predicate_false_cases(env_cache) -> None:
    env = env_cache("TakeKnife", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    assert abs(u.task.lift(u)) < 2e-3  # resting on the table
    info = _hold(env, HOLD_STEPS + 2)
    assert not info["is_success"]
    # Lifted 15 cm but not held (it falls): never a success.
    p, q = u.object_pose("knife")
    u.set_object_pose("knife", p + [0.0, 0.0, 0.15], q)
    lifts, successes = [], []
    for _ in range(HOLD_STEPS + 2):
        info = _hold(env, 1)
        lifts.append(u.task.lift(u))
        successes.append(info["is_success"])
    assert max(lifts) > 0.10 and not any(successes)
    assert not u.task.held_by_handle(u)


def test_take_knife_predicate_true_when_held_up(env_cache) -> None:
    """The expert's grasp, then the knife held >= 10 cm up for HOLD_STEPS steps: success."""
    import oat_envs

    env = env_cache("TakeKnife", "ur5e_2f85")
    u = env.unwrapped
    obs, _ = env.reset(seed=5)
    ex = oat_envs.make_expert(env)
    held_steps, success_at = 0, None
    for t in range(300):
        obs, _, _, _, info = env.step(ex(obs))
        ok = u.task.lift(u) >= 0.10 and u.task.held_by_handle(u)
        held_steps = held_steps + 1 if ok else 0
        if info["is_success"]:
            success_at = t
            break
    assert success_at is not None and held_steps == HOLD_STEPS
    assert u.task.lift(u) >= 0.10
    p, _ = u.object_pose("knife")
    assert p[2] >= HANDLE_HALF[2] + 0.10


def _shaped(d: float, scale: float) -> float:
    """The documented dense term: scale * (1 - tanh(10 d)), d [m]."""
    return scale * (1.0 - np.tanh(10.0 * d))


def test_reward_terms_from_the_object_poses(env_cache) -> None:
    """Each task's reward recomputed from MuJoCo's raw state (each body's free-joint qpos, the
    ee site's `site_xpos`; not the env's accessors or info) with objects placed at known offsets
    from their goal, and the placements' ground truth: an object on its goal earns ~ the full
    0.2, one 5 cm off 0.2 (1 - tanh 0.5) = 0.108."""
    robot = "ur5e_2f85"

    def tcp(u) -> np.ndarray:
        s = u.model.site(u.robot.ee_site).id
        return u.data.site_xpos[s] + u.data.site_xmat[s].reshape(3, 3) @ u.robot.grasp.tcp_offset

    def body(u, name: str) -> np.ndarray:
        b = u.model.body(name)
        if b.mocapid[0] >= 0:
            return u.data.mocap_pos[b.mocapid[0]].copy()
        a = u.model.jnt_qposadr[b.jntadr[0]]  # the free joint: (x, y, z, quat)
        return u.data.qpos[a : a + 3].copy()

    cases = []
    # Stack: A on B (goal) and A 5 cm beside B's top, in the air for one step.
    for off in (0.0, 0.05):
        env = env_cache("Stack", robot)
        u = env.unwrapped
        env.reset(seed=3)
        pb = body(u, "cube_b")
        u.set_object_pose("cube_a", pb + [off, 0.0, CUBE_A_HALF + CUBE_B_HALF], yaw_quat(0.0))
        info = _hold(env, 1)
        pa, pb = body(u, "cube_a"), body(u, "cube_b")
        d_goal = np.linalg.norm(pa - pb - [0.0, 0.0, CUBE_A_HALF + CUBE_B_HALF])
        want = {
            "reward_reach": _shaped(np.linalg.norm(tcp(u) - pa), 0.1),
            "reward_align": _shaped(d_goal, 0.2),
        }
        cases.append((env, info, want, "reward_align", _shaped(off, 0.2)))
    # PickPlace: the object resting in the bin, and 5 cm off the bin's centre, in it.
    for off in (0.0, 0.05):
        env = env_cache("PickPlace", robot)
        u = env.unwrapped
        env.reset(seed=3)
        b = body(u, "bin")
        u.set_object_pose("object", b + [off, 0.0, 2 * BIN_FLOOR + OBJECT_HALF], yaw_quat(0.0))
        info = _hold(env, 1)
        p = body(u, "object")
        goal = body(u, "bin") + [0.0, 0.0, 2 * BIN_FLOOR + OBJECT_HALF]
        want = {
            "reward_reach": _shaped(np.linalg.norm(tcp(u) - p), 0.1),
            "reward_place": _shaped(np.linalg.norm(p - goal), 0.2),
        }
        cases.append((env, info, want, "reward_place", _shaped(off, 0.2)))
    # TakeKnife: resting (no lift reward) and raised 5 cm (half of the 10 cm: 0.1).
    for lift in (0.0, 0.05):
        env = env_cache("TakeKnife", robot)
        u = env.unwrapped
        env.reset(seed=3)
        p, q = u.object_pose("knife")
        u.set_object_pose("knife", p + [0.0, 0.0, lift], q)
        info = _hold(env, 1)
        pk = body(u, "knife")
        want = {
            "reward_reach": _shaped(np.linalg.norm(tcp(u) - pk), 0.1),
            "reward_lift": 0.2 * float(np.clip((pk[2] - HANDLE_HALF[2]) / 0.10, 0.0, 1.0)),
        }
        cases.append((env, info, want, "reward_lift", 0.2 * lift / 0.10))
    for env, info, want, goal_term, truth in cases:
        for k, v in want.items():
            assert info[k] == pytest.approx(v, abs=1e-9), (env.spec.id, k)
        # the placement's ground truth, up to one step of settling / falling (< 6 mm)
        assert info[goal_term] == pytest.approx(truth, abs=0.012), (env.spec.id, info)
        assert not info["is_success"]  # one step: no hold count reached
