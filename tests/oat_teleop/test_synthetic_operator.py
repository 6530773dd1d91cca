"""The synthetic operator: ground truth of its geometry, and closed-loop task success through
the full OAT pipeline (the embedded default source of `collect`)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from oat_teleop.mapping import base_R_camera_for
from oat_teleop.sources.synthetic import ErrorModel, SyntheticOperator
from oat_teleop.types import CameraIntrinsics
from oat_teleop.wrist import WristEstimator

CAM = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)


def _operator(errors: ErrorModel, seed: int = 0) -> SyntheticOperator:
    return SyntheticOperator(CAM, base_R_camera_for("below").T, 2.5, errors=errors, seed=seed)


def _drive(op: SyntheticOperator, n: int = 60) -> list:
    """Engage at a robot pose, then command a slow circle with a closing hand."""
    robot0 = np.array([0.5, 0.0, 0.4])
    op.reset()
    next(op)
    op.engage(robot0, np.eye(3))
    out = []
    for k in range(n):
        target = robot0 + 0.1 * np.array([np.cos(k / 20) - 1, np.sin(k / 20), -0.3 * k / n])
        op.command(target, np.eye(3), closure=k / n)
        out.append((next(op), op.truth, op.closure))
    return out


def test_perfect_detector_gives_the_true_wrist_to_a_micrometre():
    est = WristEstimator(CAM, beta2=0.0)  # no velocity prior: the Eq. 2 optimum itself
    for frame, truth, _ in _drive(_operator(ErrorModel.perfect())):
        assert frame is not None
        pose = est.estimate(frame)
        assert np.linalg.norm(pose.position - truth.position) < 1e-6
        # The palm-plane rotation of the synthetic hand is its model frame.
        np.testing.assert_allclose(pose.rotation, truth.rotation, atol=1e-6)


def test_inverse_mapping_moves_the_hand_by_robot_motion_over_scale():
    op = _operator(ErrorModel.perfect())
    robot0 = np.array([0.5, 0.0, 0.4])
    op.reset()
    next(op)
    start = op.truth.position.copy()
    op.engage(robot0, np.eye(3))
    op.command(robot0 + np.array([0.0, 0.25, 0.0]), np.eye(3), 0.0)
    next(op)
    moved = op.truth.position - start
    # base +y is camera +x for the camera below the hand ("below" placement), scale 2.5.
    np.testing.assert_allclose(moved, [0.1, 0.0, 0.0], atol=1e-12)


def test_default_errors_match_the_stated_pixel_error_and_drop_rate():
    op = _operator(ErrorModel(), seed=3)
    errs, drops = [], 0
    from oat_teleop.hand_model import grasp_pose

    for frame, truth, closure in _drive(op, n=300):
        if frame is None:
            drops += 1
            continue
        kp = op.hand.keypoints(grasp_pose(closure), truth.rotation, truth.position)
        px = CAM.project(kp)
        size = np.ptp(px, axis=0).max()
        errs.append(np.linalg.norm(frame.landmarks_2d - px, axis=1) * 256.0 / size)
    med = float(np.median(np.concatenate(errs)))
    assert 4.5 < med < 8.0, f"median 2D error {med:.1f} px on a 256-px hand (stated ~6)"
    assert 0.01 < drops / 300 < 0.12


def test_a_hand_that_leaves_the_image_is_not_detected():
    op = _operator(ErrorModel.perfect())
    op.reset()
    next(op)
    op.engage(np.zeros(3), np.eye(3))
    op.command(np.array([0.0, 3.0, 0.0]), np.eye(3), 0.0)  # 1.2 m sideways: out of view
    assert next(op) is None


@pytest.mark.parametrize("task", ["stack", "pick-place", "take-knife"])
def test_synthetic_operator_completes_each_task_through_the_pipeline(task):
    """4 seeds per task, the pipeline on the uncalibrated focal guess (the default): at least
    half succeed (a broken pipeline completes none; the operator's rate, 75-98 % by task on
    40 seeds, is the benchmark's: `collect bench --trials 10`, `benchmarks/bench_operator.py`)."""
    from collect.bench import run_trial
    from collect.session import make_env, make_oat_interface

    env = make_env(task, "ur5e_2f85", ("front",), None, obs_type="state")
    iface = make_oat_interface(env, "synthetic")
    assert iface.intrinsics.fx == 300.0  # the guess, not the operator camera's 500 px
    results = [run_trial(env, iface, seed=s) for s in range(4)]
    env.close()
    assert sum(ok for ok, _ in results) >= 2, f"{task}: {results}"


def test_wrist_error_through_the_pipeline_with_the_exact_focal():
    """The estimate against the operator's true wrist (measurement only), exact intrinsics."""
    from collect.bench import run_trial
    from collect.session import VIRTUAL_CAMERA, make_env, make_oat_interface

    env = make_env("take-knife", "ur5e_2f85", ("front",), None, obs_type="state")
    iface = make_oat_interface(env, "synthetic", intrinsics=VIRTUAL_CAMERA)
    errors: list[float] = []
    for seed in range(3):  # the hand-scale error is drawn per episode: pool a few
        run_trial(env, iface, seed=seed)
        errors.extend(iface.closed_loop.wrist_errors)
    env.close()
    e = np.asarray(errors)
    assert e.size > 450
    # Stated bound on the absolute wrist error at default errors (5 % hand-scale error at
    # ~0.6 m dominates): median below 4 cm.
    assert np.median(e) < 0.04, f"median wrist error {np.median(e):.3f} m"


def test_error_model_is_reported_in_the_settings():
    op = _operator(dataclasses.replace(ErrorModel(), drop_prob=0.1))
    s = op.settings()
    assert s["errors"]["drop_prob"] == 0.1 and s["intrinsics"]["fx"] == 500.0
