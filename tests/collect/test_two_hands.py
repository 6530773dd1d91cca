"""Two hands, two arms through the real OAT pipelines: each hand drives its own arm, each
clutch is its own (a hand that leaves the view holds only its arm), and the hands' frames
reach the right pipeline whatever order the detector reports them in."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import oat_envs
from collect.operators import OperatorModel
from collect.session import VIRTUAL_CAMERA
from collect.two_hands import HAND_OF_ARM, SyntheticTwoHands


@pytest.fixture(scope="module")
def operator():
    env = oat_envs.make("Handover")
    op = SyntheticTwoHands(env, VIRTUAL_CAMERA, rest_out_of_view=False)  # hands always in view
    yield op
    env.close()


def test_each_hand_drives_its_own_arm_and_clutch(operator) -> None:
    env = operator.env
    u = env.unwrapped
    obs, _ = env.reset(seed=3)
    operator.reset(3)
    left_op = operator.operators[HAND_OF_ARM.index("left")]
    seen: list[list] = []
    actions = []
    errors = left_op.errors
    for t in range(150):
        if t == 20:  # the left hand leaves the view for 40 frames (1.3 s)
            left_op.errors = dataclasses.replace(errors, drop_prob=1.0, drop_burst=1.0)
        elif t == 60:
            left_op.errors = errors
        a = operator.act(obs)
        actions.append(a)
        seen.append([p.engaged for p in operator.oat.pipelines])
        obs, *_ = env.step(a)
    seen_arr = np.array(seen)
    # Both clutches engage; while the left hand is gone only arm1's clutch opens ...
    assert seen_arr[15].all()
    assert seen_arr[55, 0] and not seen_arr[55, 1]
    # ... and its arm holds still (no jump, no drift) while arm0 goes on moving.
    a1 = u.layout.arm_slices()["arm1"]
    a0 = u.layout.arm_slices()["arm0"]
    held = np.array(actions)[40:60, a1]
    assert np.abs(held - held[0]).max() < 1e-6
    moving = np.array(actions)[20:60, a0][:, :3]
    assert np.linalg.norm(moving[-1] - moving[0]) > 0.01
    # The left hand is back: its clutch re-engages without a jump of arm1's command.
    assert seen_arr[-1].all()
    jump = np.linalg.norm(np.array(actions)[61:, a1][:, :3] - held[-1, :3], axis=1)
    assert jump[0] < 0.02, jump[:5]


def test_frames_go_to_the_pipeline_of_their_hand(operator) -> None:
    """The detections arrive shuffled; every frame a pipeline gets is of its own hand."""
    env = operator.env
    u = env.unwrapped
    obs, _ = env.reset(seed=4)
    operator.reset(4)
    got = {hand: 0 for hand in HAND_OF_ARM}
    for _ in range(40):
        intents = u.layout.unpack_arms(operator.expert(obs))
        ee = [u.ee_pose(i) for i in range(2)]
        detections = []
        for op, (pos, rot, _), (p, _) in zip(operator.operators, intents, ee, strict=True):
            op.command(pos, rot, 0.0, robot_pos=p)
            f = next(op)
            if f is not None:
                detections.append(f)
        truth = {f.handedness: f.landmarks_2d.copy() for f in detections}
        operator.rng.shuffle(detections)
        action, frames = operator.oat.step(detections, ee, u.layout)
        for hand, frame in zip(HAND_OF_ARM, frames, strict=True):
            if frame is not None:
                assert np.array_equal(frame.landmarks_2d, truth[hand])
                got[hand] += 1
        obs, *_ = env.step(action)
    assert min(got.values()) >= 30, got


def test_the_operator_sees_each_arm_late() -> None:
    """The two-handed operator's view of each arm is the arm of `visual_delay_s` ago (plus
    its look jitter), never the arm as it is now."""
    env = oat_envs.make("LiftBox")
    u = env.unwrapped
    op = SyntheticTwoHands(env, VIRTUAL_CAMERA)
    obs, _ = env.reset(seed=1)
    op.reset(1)
    lag = op.plan.perception._lag
    assert lag == round(op.model.visual_delay_s / u.control_dt) > 0
    history = []
    for _ in range(40):
        obs, *_ = env.step(op.act(obs))
        history.append([u.ee_pose(i)[0] for i in range(2)])
    op.plan.perception.observe(env)  # what the operator looks at next
    for arm in range(2):
        seen = np.mean([op.plan.perception.ee_pose(arm)[0] for _ in range(200)], axis=0)
        then, now = history[-1 - lag][arm], u.ee_pose(arm)[0]
        assert np.linalg.norm(seen - then) < 0.002  # the jitter averages out
        assert np.linalg.norm(now - then) > 0.01  # the arms moved since: now is not seen
    env.close()


def test_open_hands_open_the_grippers_fully() -> None:
    """The two-handed operator's open hands (the "wide" grasp) give each 2F-85 its fully open
    ctrl through the real retargeting, as the robot spec defines it; the one-handed operator's
    relaxed flat hand ("power") leaves it partly closed (the LiftBox failures' cause)."""
    from oat_teleop.sources.synthetic import ErrorModel

    env = oat_envs.make("LiftBox")
    u = env.unwrapped
    hand = {}
    for grasp in ("wide", "power"):
        op = SyntheticTwoHands(env, VIRTUAL_CAMERA, errors=ErrorModel.perfect())
        for o in op.operators:
            o.grasp = grasp
        obs, _ = env.reset(seed=0)
        op.reset(0)
        for _ in range(30):  # 1 s: both clutches engaged, the hands open, the arms moving
            a = op.act(obs)
            obs, *_ = env.step(a)
        hand[grasp] = [float(np.ravel(c[2])[0]) for c in u.layout.unpack_arms(a)]
    env.close()
    open_ctrl = [float(a.robot.grasp.open_ctrl[0]) for a in u.arms]
    span = [float(a.robot.grasp.close_ctrl[0]) - o for a, o in zip(u.arms, open_ctrl, strict=True)]
    assert np.allclose(hand["wide"], open_ctrl, atol=0.01 * span[0]), hand
    assert min(h - o for h, o in zip(hand["power"], open_ctrl, strict=True)) > 0.05 * span[0], hand


def test_a_resting_arm_holds_exactly_while_its_hand_is_out_of_view() -> None:
    """The person lowers the hand whose arm is to hold still out of the camera's view (arm1's
    while arm0 picks the bar, arm0's while arm1 reaches for the bar it holds up): that arm's
    command does not move at all (no detector noise reaches it) and arm0 keeps the bar in its
    fingers; the hand comes back when its arm has to move, and its clutch re-anchors with
    no jump of the command. The person judges the bar where it is (no misjudgement of
    objects): what is under test is the resting hand and its clutch, not whether one
    seed's misjudged grasp holds (the operator's success rate is a benchmark's)."""
    env = oat_envs.make("Handover")
    u = env.unwrapped
    model = OperatorModel(object_bias_m=0.0, yaw_bias_rad=0.0)
    op = SyntheticTwoHands(env, VIRTUAL_CAMERA, operator_model=model)
    obs, _ = env.reset(seed=0)
    op.reset(0)
    a0, a1 = (u.layout.arm_slices()[f"arm{i}"] for i in range(2))
    rows = []
    for _ in range(20 * 30):
        a = op.act(obs)
        name = op.plan.expert.phase_name
        engaged = [p.engaged for p in op.oat.pipelines]
        rows.append((name, a.copy(), engaged, u.hand_touches("bar", 0)))
        obs, *_ = env.step(a)
        if name == "arm1_close":
            break
    names = [r[0] for r in rows]
    assert "arm1_close" in names, names[-1]
    first = names.index("arm1_above")
    # arm0 holds the bar up while arm1 comes for it: its clutch opens, its command is frozen
    held = [r for r in rows[first + 30 :] if r[0] in ("arm1_above", "arm1_align", "arm1_descend")]
    assert len(held) > 30
    cmd0 = np.array([r[1][a0] for r in held])
    assert np.array_equal(cmd0, np.broadcast_to(cmd0[0], cmd0.shape))
    assert not any(r[2][0] for r in held) and all(r[3] for r in held)
    # arm1 rested out of view while arm0 picked (first 2 s), then engaged for its moves
    early = np.array([r[1][a1] for r in rows[30:60]])
    assert np.array_equal(early, np.broadcast_to(early[0], early.shape))
    assert not any(r[2][1] for r in rows[30:60]) and all(r[2][1] for r in held)
    # the re-anchor: arm1's command moves on smoothly from where it was held
    back = next(t for t in range(60, len(rows)) if rows[t][2][1])
    steps = np.diff(np.array([r[1][a1][:3] for r in rows[back - 2 : back + 10]]), axis=0)
    assert np.linalg.norm(steps, axis=1).max() < 0.02
    env.close()
