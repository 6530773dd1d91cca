"""Two arms: the bimanual set-up, the one-QP IK of both arms, the Handover / LiftBox tasks and
their experts (success over a few seeds; 20 in benchmarks/bench_bimanual.py), and that the
arms never touch each other."""

from __future__ import annotations

import gymnasium as gym
import mink
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import oat_envs
from oat_envs.ik_multi import ARM_CLEARANCE
from oat_envs.tasks.expert import topdown_rotation

TWO_ARM_TASKS = tuple(oat_envs.TASKS.with_arms(2))


@pytest.fixture(scope="module")
def envs():
    cache = {name: oat_envs.make(name) for name in TWO_ARM_TASKS}
    yield cache
    for env in cache.values():
        env.close()


def _rot_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(mink.SO3.from_matrix(a.T @ b).log()))


def _inter_arm_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Contacts between a body named arm0/... and one named arm1/... (read from the names,
    independently of the env's own bookkeeping)."""
    n = 0
    for i in range(data.ncon):
        b1 = model.body(model.geom_bodyid[data.contact.geom1[i]]).name
        b2 = model.body(model.geom_bodyid[data.contact.geom2[i]]).name
        arms = {b1.split("/")[0], b2.split("/")[0]}
        n += arms == {"arm0", "arm1"}
    return n


def test_registered_through_the_task_registry() -> None:
    assert TWO_ARM_TASKS == ("Handover", "LiftBox")
    for name in TWO_ARM_TASKS:
        entry = oat_envs.TASKS[name]
        assert gym.spec(entry.env_id).entry_point == "oat_envs.bimanual_env:BimanualEnv"
        assert oat_envs.TASKS.resolve(entry.slug) is entry
    assert oat_envs.TASKS["LiftBox"].slug == "lift-box"


@pytest.mark.xdist_group("bimanual_envs")
def test_action_is_the_two_arm_blocks(envs) -> None:
    u = envs["Handover"].unwrapped
    layout = u.layout
    assert layout.arm_names == ("arm0", "arm1")
    assert layout.size == 2 * 10 == u.action_space.shape[0]
    assert layout.blocks["arm1/ee_pos"] == slice(10, 13)
    assert layout.blocks["arm1/hand"] == slice(19, 20)
    assert layout.names[0] == "arm0.wrist_x" and layout.names[-1] == "arm1.gripper/fingers_actuator"
    # Each arm's block drives that arm's actuators in the model.
    assert [u.model.actuator(i).name for i in u._hand_act[1]] == ["arm1/gripper/fingers_actuator"]
    with pytest.raises(ValueError, match="shape"):
        u.step(np.zeros(10))


@pytest.mark.xdist_group("bimanual_envs")
@pytest.mark.parametrize("task", TWO_ARM_TASKS)
def test_check_env(task: str, envs) -> None:
    env = envs[task]
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs["agent_pos"].shape == (len(env.unwrapped.agent_pos_names),) == (2 * 15,)


@pytest.mark.xdist_group("bimanual_envs")
def test_both_arm_ik_reaches_targets(envs) -> None:
    """Both arms hold random targets at once: each simulated ee ends <= 2 mm, <= 1 deg off."""
    env = envs["LiftBox"]
    u = env.unwrapped
    rng = np.random.default_rng(3)
    worst_p = worst_r = 0.0
    for _ in range(3):
        env.reset(seed=0)
        targets = []
        for y_range in ((-0.45, -0.15), (0.15, 0.45)):
            pos = np.array([rng.uniform(0.35, 0.6), rng.uniform(*y_range), rng.uniform(0.2, 0.4)])
            targets.append(
                (pos, topdown_rotation(rng.uniform(-np.pi, 0.0), rng.uniform(-0.4, 0.4)))
            )
        action = u.layout.pack_arms([(p, r, [0.0]) for p, r in targets])
        for _ in range(75):  # 2.5 s
            _, _, _, _, info = env.step(action)
        assert info["ik_reachable"], info
        for arm, (pos, rot) in enumerate(targets):
            p, r = u.ee_pose(arm)
            worst_p = max(worst_p, float(np.linalg.norm(p - pos)))
            worst_r = max(worst_r, _rot_err(r, rot))
    assert worst_p <= 0.002, worst_p
    assert np.rad2deg(worst_r) <= 1.0, np.rad2deg(worst_r)


@pytest.mark.xdist_group("bimanual_envs")
def test_ik_keeps_the_arms_apart_when_sent_to_the_same_point(envs) -> None:
    """Both wrists commanded to one point: the QP's inter-arm limit stops them short (the
    targets are flagged unreachable) and the simulated arms never touch."""
    env = envs["LiftBox"]
    u = env.unwrapped
    env.reset(seed=0)
    rot = topdown_rotation(-np.pi / 2)
    point = np.array([0.5, 0.0, 0.3])
    action = u.layout.pack_arms([(point, rot, [0.0]), (point, rot, [0.0])])
    for _ in range(90):
        _, _, _, _, info = env.step(action)
        assert _inter_arm_contacts(u.model, u.data) == 0
    assert not info["ik_reachable"]
    gap = float(np.linalg.norm(u.ee_pose(0)[0] - u.ee_pose(1)[0]))
    assert gap > 0.05, gap  # the two wrists did not meet
    # The limit is a velocity damper: it lets the gap close to about its clearance.
    assert u.ik.arm_distance() >= ARM_CLEARANCE / 2


def _run(env, seed: int, keep_arm1_home: bool = False) -> tuple[bool, int]:
    """One expert episode; (success, the most arm0-arm1 contacts seen in a step)."""
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    expert = oat_envs.make_expert(env)
    hold = u.layout.arms[1].pack(*u.ee_pose(1), np.zeros(1))
    worst = 0
    for _ in range(env.spec.max_episode_steps):
        a = expert(obs)
        if keep_arm1_home:
            a[u.layout.arm_slices()["arm1"]] = hold
        obs, _, _, _, info = env.step(a)
        worst = max(worst, _inter_arm_contacts(u.model, u.data))
        if info["is_success"]:
            return True, worst
    return False, worst


@pytest.mark.xdist_group("bimanual_envs")
@pytest.mark.parametrize("task", TWO_ARM_TASKS)
def test_expert_solves_task_and_the_arms_never_touch(task: str, envs) -> None:
    # Handover's third seed: test_handover_giver_lets_go_only_once_the_receiver_holds
    seeds = (100, 101) if task == "Handover" else (100, 101, 102)
    results = [_run(envs[task], seed) for seed in seeds]
    assert all(ok for ok, _ in results), results  # 20-seed rates: bench_bimanual.py
    assert all(c == 0 for _, c in results), results


@pytest.mark.xdist_group("bimanual_envs")
def test_one_arm_alone_cannot_lift_the_box_level(envs) -> None:
    ok, _ = _run(envs["LiftBox"], 100, keep_arm1_home=True)
    assert not ok
    p, q = envs["LiftBox"].unwrapped.object_pose("box")
    from oat_envs.tasks.lift_box import tilt

    assert tilt(q) > np.deg2rad(8.0) or p[2] < 0.04 + 0.1


@pytest.mark.xdist_group("bimanual_envs")
def test_handover_giver_lets_go_only_once_the_receiver_holds(envs) -> None:
    """arm1's first descent aimed 7 cm across the bar end (a misjudged bar: both its open pads
    pass beside the bar) and it closes on nothing: arm0 does not let go, arm1 opens, lines up
    again and closes around the bar, and only then arm0 opens; read from the simulator (the
    true bar, the true grasp centre); the episode succeeds and the arms never touch."""
    from oat_envs.tasks.handover import GRASP_ALONG, bar_point

    env = envs["Handover"]
    u = env.unwrapped
    obs, _ = env.reset(seed=102)
    expert = oat_envs.make_expert(env)
    action = expert(obs)
    descend = next(ph for ph in expert.phases if ph.name == "arm1_descend")
    aim = descend.on_enter

    def misjudged() -> None:
        aim()
        y = expert.memo["yaw1"]
        expert.memo["down1"] = expert.memo["down1"] + 0.07 * np.array([np.cos(y), np.sin(y), 0])

    descend.on_enter = misjudged
    open1 = float(u.arms[1].robot.grasp.open_ctrl[0])
    span1 = float(u.arms[1].robot.grasp.close_ctrl[0]) - open1
    close0 = float(u.arms[0].robot.grasp.close_ctrl[0])
    closings, releasing_at, worst, ok = 0, [], 0, False
    for _ in range(env.spec.max_episode_steps):
        obs, _, _, _, info = env.step(action)
        worst = max(worst, _inter_arm_contacts(u.model, u.data))
        if info["is_success"]:
            ok = True
            break
        p, q = u.object_pose("bar")
        y = expert.memo.get("yaw1", 0.0)
        d = u.tcp_position(1) - bar_point(p, q, GRASP_ALONG)
        across = abs(float(d[0] * np.cos(y) + d[1] * np.sin(y)))
        prev = [float(np.ravel(c[2])[0]) for c in u.layout.unpack_arms(action)]
        action = expert(obs)
        now = [float(np.ravel(c[2])[0]) for c in u.layout.unpack_arms(action)]
        closings += now[1] > prev[1] and prev[1] <= open1 + 0.02 * span1  # arm1 starts to close
        if now[0] < prev[0] and prev[0] >= close0 - 1e-6:  # arm0 starts to open
            releasing_at.append(across)
    assert ok and worst == 0, (ok, worst)
    assert closings >= 2, closings  # it closed beside the bar, then around it
    assert len(releasing_at) >= 1 and max(releasing_at) < 0.012, releasing_at


@pytest.mark.xdist_group("bimanual_envs")
def test_liftbox_box_tipping_while_the_hands_come_down_sends_both_hands_back_up(envs) -> None:
    """The box tipped 10 deg about its long axis when the open hands are 2 cm above their
    grasp height (as a finger pushing its top edge does): both hands go back up to the align
    height (the true tcp heights) before coming down again, and the episode still succeeds."""
    from oat_envs.tasks.lift_box import ALIGN_HEIGHT, BOX_HALF, tilt

    env = envs["LiftBox"]
    u = env.unwrapped
    obs, _ = env.reset(seed=100)
    expert = oat_envs.make_expert(env)
    roll = np.zeros(4)
    mujoco.mju_axisAngle2Quat(roll, np.array([0.0, 1.0, 0.0]), np.deg2rad(10.0))
    tipped, after, ok = None, [], False
    for _ in range(env.spec.max_episode_steps):
        action = expert(obs)
        obs, _, _, _, info = env.step(action)
        if info["is_success"]:
            ok = True
            break
        heights = [u.tcp_position(a)[2] - BOX_HALF[2] for a in (0, 1)]
        if tipped is not None:
            after.append(heights)
        elif expert.phase_name == "descend" and max(heights) < 0.02:
            p, q = u.object_pose("box")  # tipped where the expert looks next
            mujoco.mju_mulQuat(q, q.copy(), roll)
            u.set_object_pose("box", p + np.array([0.0, 0.0, 0.004]), q)
            mujoco.mj_forward(u.model, u.data)
            tipped = tilt(u.object_pose("box")[1])
    assert tipped is not None and tipped > np.deg2rad(9.0), tipped
    assert "hop" in [ph.name for ph in expert.phases]
    highest = np.max(after, axis=0)
    assert np.all(highest > ALIGN_HEIGHT - 0.01), highest  # both hands went back up
    assert ok
