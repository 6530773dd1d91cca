import json

import numpy as np
import pytest
from oat_method_helpers import CAMERA, FACING
from toy_hands import toy_gripper

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.mapping import base_R_camera_for
from oat_teleop.pipeline import STAGES, PipelineConfig, build_pipeline
from oat_teleop.types import HandFrame

EE = (np.array([0.4, 0.0, 0.3]), np.eye(3))
MODEL = HandModel("right")


def frame_at(pos, closure=0.0, t=0.0) -> HandFrame:
    kp = MODEL.keypoints(grasp_pose(closure), FACING, np.asarray(pos, float))
    return hand_frame_from_keypoints(kp, CAMERA, "right", t=t)


def make(**kw):
    return build_pipeline(CAMERA, toy_gripper(), "ur5e_2f85", placement="front", **kw)


def test_engaged_pipeline_follows_the_hand_relative_and_scaled():
    pipe = make(position_scale=2.0, filter_config=None, rotation_filter_config=None, beta2=0.0)
    pipe.engage()
    home = np.array([0.0, 0.0, 0.5])
    for k in range(5):  # warm-up, then anchor
        cmd = pipe.step(frame_at(home, t=k / 30), EE)
    assert pipe.engaged and cmd.engaged
    np.testing.assert_allclose(cmd.wrist_position, EE[0], atol=1e-6)
    cmd = pipe.step(frame_at(home + [0.02, -0.03, -0.05], t=0.2), EE)
    want = EE[0] + 2.0 * base_R_camera_for("front") @ np.array([0.02, -0.03, -0.05])
    np.testing.assert_allclose(cmd.wrist_position, want, atol=1e-6)
    assert set(pipe.timings) == set(STAGES) and pipe.timings["total"] > 0
    json.dumps(pipe.settings())  # plain data, saveable beside a dataset


def test_gripper_follows_the_pinch():
    pipe = make()
    pipe.engage()
    cmds = [
        pipe.step(frame_at([0, 0, 0.5], c, k / 30), EE)
        for k, c in enumerate(np.r_[np.zeros(6), np.linspace(0, 1, 20)])
    ]
    q_open, q_closed = cmds[5].hand[0], cmds[-1].hand[0]
    assert q_closed > q_open + 0.05  # toy gripper: q grows as the gap closes


def test_missing_frames_hold_then_disengage_and_reanchor_without_jump():
    pipe = make(config=PipelineConfig(no_hand_timeout_frames=5, warmup_frames=2))
    pipe.engage()
    t = 0.0
    for _ in range(6):
        t += 1 / 30
        cmd = pipe.step(frame_at([0, 0, 0.5], t=t), EE)
    for _ in range(3):
        t += 1 / 30
        cmd = pipe.step(frame_at([0.05, 0, 0.5], t=t), EE)
    held = cmd
    for k in range(8):
        cmd = pipe.step(None, (held.wrist_position, held.wrist_rotation))
        np.testing.assert_allclose(cmd.wrist_position, held.wrist_position)
        np.testing.assert_allclose(cmd.hand, held.hand)
        assert cmd.engaged == (k < 5)
    assert not pipe.engaged
    # the hand comes back somewhere else: the robot must not jump there
    for _ in range(6):
        t += 1 / 30
        cmd = pipe.step(
            frame_at([-0.1, 0.05, 0.6], t=t), (held.wrist_position, held.wrist_rotation)
        )
        np.testing.assert_allclose(cmd.wrist_position, held.wrist_position, atol=1e-9)
    assert pipe.engaged  # re-anchored


def test_invalid_and_garbage_frames_never_make_nan():
    pipe = make()
    pipe.engage()
    rng = np.random.default_rng(0)
    for k in range(5):
        pipe.step(frame_at([0, 0, 0.5], t=k / 30), EE)
    kp = MODEL.keypoints(grasp_pose(0.2), FACING, [0.0, 0.0, -0.5])
    behind = HandFrame(0.3, CAMERA.project(kp), kp - kp[0], "right", 1.0, (640, 480))
    flat = np.zeros((21, 3))
    flat[1:, 0] = np.linspace(0.01, 0.2, 20)
    collinear = HandFrame(0.4, CAMERA.project(flat + [0, 0, 0.5]), flat, "right", 1.0, (640, 480))
    before = pipe.last_command
    for bad in (behind, collinear):
        cmd = pipe.step(bad, EE)
        np.testing.assert_allclose(cmd.wrist_position, before.wrist_position)
    assert pipe.num_invalid == 2
    for k in range(40):  # random but well-formed detections
        l3 = rng.normal(scale=0.05, size=(21, 3))
        l3 -= l3[0]
        f = HandFrame(1 + k / 30, rng.uniform(0, 640, (21, 2)), l3, "right", 0.5, (640, 480))
        cmd = pipe.step(f, EE)
        assert np.all(np.isfinite(cmd.wrist_position)) and np.all(np.isfinite(cmd.hand))
        assert np.all(np.isfinite(cmd.wrist_rotation))
    with pytest.raises(ValueError, match="finite"):
        pipe.step(None, (np.array([np.nan, 0, 0]), np.eye(3)))
