"""The simulated operator model (`collect.operators`): what it sees, when it reacts, and that it
never reads the env's exact state or the controller's internal target.

References are independent of the code under test: the env's true state recorded by the test
itself, step by step, and the device constants."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from collect.interfaces import (
    KEY_POS_STEP,
    KEY_ROT_STEP,
    SPACEMOUSE_MAX_ANG_VEL,
    SPACEMOUSE_MAX_VEL,
    DeltaController,
)
from collect.operators import (
    OperatorModel,
    PerceivedEnv,
    Perception,
    Planner,
    SimKeyboard,
    SimSpaceMouse,
)
from collect.session import make_env

NOISELESS = OperatorModel(look_jitter_m=0.0, object_bias_m=0.0, yaw_bias_rad=0.0)


@pytest.fixture(scope="module")
def stack_env():
    env = make_env("stack", "ur5e_2f85", ("front",), None, obs_type="state")
    yield env
    env.close()


def _drive(env, controller, steps: int, seed: int = 3):
    """Run `controller` on env; record the true ee position and the cube's position."""
    obs, _ = env.reset(seed=seed)
    controller.reset(env, obs, seed=seed)
    u = env.unwrapped
    true_ee, true_cube, cmds = [u.ee_pose()[0]], [u.object_pose("cube_a")[0]], []
    for _ in range(steps):
        step = controller.act(obs)
        cmds.append(step)
        obs, *_ = env.step(step.action)
        true_ee.append(u.ee_pose()[0])
        true_cube.append(u.object_pose("cube_a")[0])
    return np.array(true_ee), np.array(true_cube), cmds


def test_perception_is_the_true_scene_delayed_by_the_visual_delay(stack_env):
    env = stack_env
    dt = env.unwrapped.control_dt
    model = dataclasses.replace(NOISELESS, visual_delay_s=0.2)
    lag = round(0.2 / dt)
    op = SimKeyboard(model)
    ctrl = DeltaController("keyboard", op, env.unwrapped.robot.action_layout)
    true_ee, _, _ = _drive(env, ctrl, 40)
    # after step k the operator's last look (taken at the start of step k) showed the robot of
    # step k - lag: compare with the recorded truth
    seen = op.planner.perception.ee_pose()[0]
    k = len(true_ee) - 2  # the look of the last act() saw the state before the last env.step
    np.testing.assert_allclose(seen, true_ee[k - lag], atol=1e-12)
    assert np.linalg.norm(true_ee[k] - true_ee[k - lag]) > 0.005  # the robot did move meanwhile


def test_object_misjudgement_is_per_episode_with_the_stated_spread(stack_env):
    env = stack_env
    model = dataclasses.replace(NOISELESS, object_bias_m=0.006)
    p = Perception(model)
    u = env.unwrapped
    errs = []
    for seed in range(120):
        env.reset(seed=seed)
        p.reset(env, seed)
        truth = u.object_pose("cube_a")[0]
        e1 = p.object_pose("cube_a")[0] - truth
        e2 = p.object_pose("cube_a")[0] - truth
        np.testing.assert_allclose(e1, e2, atol=1e-12)  # no jitter: the same each look
        errs.append(e1)
    std = np.std(np.asarray(errs), axis=0)
    assert np.all((std > 0.0045) & (std < 0.0075)), std  # 0.006 m, 120 samples: +-25 %


def test_the_operator_cannot_read_the_simulator_state(stack_env):
    env = stack_env
    env.reset(seed=0)
    p = Perception(NOISELESS)
    p.reset(env, 0)
    world = PerceivedEnv(env, p)
    with pytest.raises(AttributeError, match="cannot read env.data"):
        _ = world.data
    # the task plan runs on the perceived world alone
    from oat_envs import make_expert

    action = make_expert(world)(None)
    assert np.all(np.isfinite(action))


def test_reaction_time_holds_the_command_after_each_decision(stack_env):
    env = stack_env
    dt = env.unwrapped.control_dt
    model = dataclasses.replace(NOISELESS, reaction_time_s=0.3)
    react = round(0.3 / dt)
    planner = Planner(model)
    obs, _ = env.reset(seed=1)
    planner.reset(env, 1)
    layout = env.unwrapped.robot.action_layout
    intents, phases = [], []
    for _ in range(200):
        pos, rot, closure = planner.step(env)
        intents.append(np.concatenate([pos, rot.ravel(), [closure]]))
        phases.append(planner.expert.index)
        hand = env.unwrapped.robot.grasp.open_ctrl
        obs, *_ = env.step(layout.pack(pos, rot, hand))
    intents, phases = np.array(intents), np.array(phases)
    changes = np.flatnonzero(np.diff(phases)) + 1  # the step at which a new phase was chosen
    assert changes.size >= 1
    for c in changes:
        held = intents[c : c + react + 1]
        assert np.ptp(held, axis=0).max() < 1e-12, f"command moved within {react} steps of {c}"


def test_keyboard_operator_presses_one_key_at_robosuite_steps_and_ignores_the_target(stack_env):
    env = stack_env
    op = SimKeyboard(OperatorModel())
    obs, _ = env.reset(seed=2)
    op.reset(env, obs, seed=2)
    nan = np.full(3, np.nan)
    presses = 0
    for _ in range(60):
        cmd = op.read(obs, nan, np.full((3, 3), np.nan))  # the controller's target: unused
        d = np.concatenate([cmd.dpos, cmd.drot])
        assert np.all(np.isfinite(d))
        nz = np.flatnonzero(d)
        assert nz.size <= 1
        if nz.size:
            presses += 1
            step = KEY_POS_STEP if nz[0] < 3 else KEY_ROT_STEP
            assert abs(d[nz[0]]) == pytest.approx(step)
        obs, *_ = env.step(_hold_action(env))  # the robot stays: the operator keeps pressing
    assert presses > 30  # it is moving towards the first target


def _hold_action(env):
    u = env.unwrapped
    pos, rot = u.ee_pose()
    return u.robot.action_layout.pack(pos, rot, u.robot.grasp.open_ctrl)


def test_spacemouse_operator_stays_within_the_device_full_scale(stack_env):
    env = stack_env
    op = SimSpaceMouse(OperatorModel())
    ctrl = DeltaController("spacemouse", op, env.unwrapped.robot.action_layout)
    dt = env.unwrapped.control_dt
    _, _, steps = _drive(env, ctrl, 90)
    # per-axis velocities from the recorded actions (the target's change per step)
    targets = np.array([s.action[:3] for s in steps])
    v = np.abs(np.diff(targets, axis=0)) / dt
    assert v.max() <= SPACEMOUSE_MAX_VEL + 1e-9
    assert v.max() > 0.9 * SPACEMOUSE_MAX_VEL  # far from the first target: full deflection
    rot = np.array([s.action[3:9] for s in steps])
    assert np.all(np.isfinite(rot)) and SPACEMOUSE_MAX_ANG_VEL > 0


def test_delta_operator_predicts_the_robot_from_what_it_saw_plus_what_it_sent(stack_env):
    env = stack_env
    dt = env.unwrapped.control_dt
    lag = round(NOISELESS.visual_delay_s / dt)
    op = SimKeyboard(NOISELESS)
    ctrl = DeltaController("keyboard", op, env.unwrapped.robot.action_layout)
    true_ee, _, steps = _drive(env, ctrl, 50)
    # the last prediction: the true ee `lag` steps before the last look + the deltas sent since
    k = len(true_ee) - 2
    sent = np.array([s.action[:3] for s in steps])
    deltas = np.diff(np.vstack([true_ee[0], sent]), axis=0)  # dpos of each act (target starts
    # at the ee pose of the reset); the frame in view (after env step k - lag) reflects the acts
    # before index k - lag; predicted_pose() adds the `lag` most recent acts' deltas
    expected = true_ee[k - lag] + deltas[k - lag + 1 : k + 1].sum(axis=0)
    got, _ = op.predicted_pose()
    np.testing.assert_allclose(got, expected, atol=1e-9)


@pytest.mark.parametrize("interface", ["keyboard", "spacemouse", "oat"])
def test_each_interface_completes_stack_with_the_shared_model(interface, stack_env):
    """One seed per interface here; `collect bench --trials 10` gives the rates."""
    from collect.bench import make_interface, run_trial

    env = stack_env
    iface = make_interface(interface, "simulated", env, model=OperatorModel())
    ok, t = run_trial(env, iface, seed=0)
    assert ok, f"{interface}: no success in {t:.1f} s"
    assert 4.0 < t < 20.0  # slower than the 6.7 s scripted expert, within the time limit


def _surface_distance(tcp, centre, quat, half):
    """Distance [m] from `tcp` to an upright cube of half size `half` (yaw from `quat`)."""
    w, z = quat[0], quat[3]
    yaw = 2.0 * np.arctan2(z, w)
    c, s = np.cos(yaw), np.sin(yaw)
    d = tcp - centre
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    return float(np.linalg.norm(local - np.clip(local, -half, half)))


def test_the_misjudgement_shrinks_as_the_robot_nears_the_object(stack_env):
    """Relative alignment: the full misjudgement with the robot far away, and near the cube
    the share `clip(d / alignment_range_m, alignment_floor, 1)` of it, d = the tcp's distance
    to the cube's surface (from the task's cube size, not the model's geoms)."""
    from oat_envs.tasks.stack import CUBE_A_HALF

    env = stack_env
    u = env.unwrapped
    model = dataclasses.replace(NOISELESS, object_bias_m=0.006, visual_delay_s=0.0)
    planner = Planner(model)
    env.reset(seed=4)
    planner.reset(env, 4)
    p = planner.perception
    truth, quat = u.object_pose("cube_a")
    assert _surface_distance(u.tcp_position(), truth, quat, CUBE_A_HALF) > 0.1
    full = p.object_pose("cube_a")[0] - truth
    assert np.linalg.norm(full) > 0.003
    shares = []
    layout = u.robot.action_layout
    for _ in range(300):
        pos, rot, _ = planner.step(env)
        env.step(layout.pack(pos, rot, u.robot.grasp.open_ctrl))
        p.observe(env)  # no delay: what it sees is the scene after this step
        d = _surface_distance(u.tcp_position(), truth, quat, CUBE_A_HALF)
        err = p.object_pose("cube_a")[0] - truth
        share = np.clip(d / model.alignment_range_m, model.alignment_floor, 1.0)
        np.testing.assert_allclose(err, share * full, atol=2e-4)
        shares.append(share)
        if planner.expert.phase_name == "close":
            break
    assert min(shares) == pytest.approx(model.alignment_floor)  # it got down to the cube


@pytest.mark.parametrize("alignment_range_m, share", [(0.1, 0.25), (0.0, 1.0)])
def test_the_operator_re_aims_its_grasp_as_its_view_sharpens(stack_env, alignment_range_m, share):
    """The close's target: where the operator first judged cube A (the full misjudgement)
    without relative alignment; with it, the sharper view at the cube (the floor's share).
    A move under way keeps the aim it started with (only the moves not yet begun re-aim)."""
    env = stack_env
    u = env.unwrapped
    model = dataclasses.replace(NOISELESS, object_bias_m=0.006, alignment_range_m=alignment_range_m)
    planner = Planner(model)
    env.reset(seed=5)
    planner.reset(env, 5)
    truth = u.object_pose("cube_a")[0]
    full = planner.perception.object_pose("cube_a")[0] - truth
    layout = u.robot.action_layout
    started: dict[int, object] = {}
    for _ in range(400):
        pos, rot, _ = planner.step(env)
        e = planner.expert
        assert e.phases[e.index] is started.setdefault(e.index, e.phases[e.index])
        env.step(layout.pack(pos, rot, u.robot.grasp.open_ctrl))
        if e.phase_name == "close":
            break
    assert planner.expert.phase_name == "close" and len(started) >= 3
    aim = planner.expert.phases[planner.expert.index].tcp
    np.testing.assert_allclose(aim[:2] - truth[:2], share * full[:2], atol=2e-4)
    assert (planner.reaims > 0) == (alignment_range_m > 0)
