import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oat_method_helpers import CAMERA, random_rotation, synthetic_frame

from oat_teleop.hand_model import HandModel, grasp_pose
from oat_teleop.types import HandFrame
from oat_teleop.wrist import WristEstimator, matching_error, palm_rotation

MIRROR = np.diag([-1.0, 1.0, 1.0])  # a mirror of camera space (x -> -x)
seeds = st.integers(0, 2**32 - 1)
FAST = settings(max_examples=40, deadline=None)


def _landmarks(seed: int, handedness: str = "right") -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    rot = random_rotation(rng)
    pose = grasp_pose(rng.uniform(0, 1), spread=rng.uniform(0, 0.2))
    lm = HandModel(handedness).keypoints(pose, rot, rng.normal(size=3))
    lm += rng.normal(scale=0.003, size=lm.shape)  # detector-like 3D noise
    return lm, rot


@FAST
@given(seeds)
def test_rotation_is_orthonormal_with_det_one(seed):
    r = palm_rotation(*_landmarks(seed)[:1], "right")
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-9)


@FAST
@given(seeds, st.sampled_from(["left", "right"]))
def test_rotation_is_equivariant(seed, hand):
    lm, _ = _landmarks(seed, hand)
    q = random_rotation(np.random.default_rng(seed + 1))
    np.testing.assert_allclose(
        palm_rotation(lm @ q.T, hand), q @ palm_rotation(lm, hand), atol=1e-8
    )


@FAST
@given(seeds)
def test_left_and_right_are_mirror_symmetric(seed):
    lm, _ = _landmarks(seed, "right")
    r_right = palm_rotation(lm, "right")
    r_left = palm_rotation(lm @ MIRROR.T, "left")
    np.testing.assert_allclose(r_left, MIRROR @ r_right @ np.diag([1.0, -1.0, 1.0]), atol=1e-9)
    # and a mirrored right hand really is a left hand: the model agrees
    rng = np.random.default_rng(seed)
    rot = random_rotation(rng)
    pose = grasp_pose(0.5)
    left = HandModel("left").keypoints(pose, rot)
    np.testing.assert_allclose(palm_rotation(left, "left"), rot, atol=1e-9)


@FAST
@given(seeds, st.sampled_from(["left", "right"]))
def test_rotation_matches_the_model_frame_and_normal_points_out_of_the_palm(seed, hand):
    rng = np.random.default_rng(seed)
    rot = random_rotation(rng)
    lm = HandModel(hand).keypoints(grasp_pose(rng.uniform(0, 1)), rot)
    r = palm_rotation(lm, hand)
    np.testing.assert_allclose(r, rot, atol=1e-9)
    # fingers flex towards +z: a curled fingertip lies on the +z (palmar) side
    curled = HandModel(hand).keypoints(grasp_pose(0.8), rot)
    assert (curled[12] @ r[:, 2]) > 0.03


def test_degenerate_palm_and_bad_shapes_raise():
    lm = np.zeros((21, 3))
    lm[[5, 9, 13, 17]] = np.outer([1, 2, 3, 4], [0.02, 0.0, 0.0])  # collinear palm
    with pytest.raises(ValueError, match="degenerate palm"):
        palm_rotation(lm, "right")
    with pytest.raises(ValueError, match="shape"):
        palm_rotation(np.zeros((20, 3)), "right")
    bad = HandModel().keypoints(grasp_pose(0))
    bad[9, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        palm_rotation(bad, "right")


@pytest.mark.parametrize("hand", ["left", "right"])
def test_exact_intrinsics_and_noise_free_landmarks_give_submicron_position(hand):
    rng = np.random.default_rng(3)
    est = WristEstimator(CAMERA)
    errs = []
    for _ in range(50):
        est.reset()
        frame, pos, rot = synthetic_frame(rng, handedness=hand)
        w = est.estimate(frame)
        assert w.valid
        errs.append(np.linalg.norm(w.position - pos))
        np.testing.assert_allclose(w.rotation, rot, atol=1e-9)
    assert max(errs) <= 1e-6  # paper: 9.5e-7 m


def test_position_error_grows_linearly_with_focal_error():
    rng = np.random.default_rng(4)
    frames = [synthetic_frame(rng) for _ in range(30)]
    mean_err = {}
    for e in (0.05, 0.10, 0.20):
        est = WristEstimator(CAMERA.scaled(1.0 + e), beta2=0.0, refit=False)  # Eq. 2 alone
        mean_err[e] = np.mean([np.linalg.norm(est.estimate(f).position - p) for f, p, _ in frames])
    depth = np.mean([p[2] for _, p, _ in frames])
    for e, err in mean_err.items():
        # a focal scaled by (1 + e) scales the depth by (1 + e): error about e * |p|
        assert err == pytest.approx(e * depth, rel=0.15)
    assert mean_err[0.2] / mean_err[0.1] == pytest.approx(2.0, rel=0.1)
    assert mean_err[0.1] / mean_err[0.05] == pytest.approx(2.0, rel=0.1)


def test_robust_loss_resists_a_bad_landmark():
    rng = np.random.default_rng(5)
    frame, pos, _ = synthetic_frame(rng)
    l2 = frame.landmarks_2d.copy()
    l2[8] += [60.0, -40.0]  # one landmark badly off
    l2 += rng.normal(scale=0.5, size=l2.shape)
    bad = HandFrame(0.0, l2, frame.landmarks_3d, "right", 1.0, frame.image_size)
    err = {}
    for loss in ("l2", "huber", "cauchy"):
        est = WristEstimator(CAMERA, loss=loss, max_iterations=10)
        err[loss] = np.linalg.norm(est.estimate(bad).position - pos)
    assert err["huber"] < 0.5 * err["l2"]
    assert err["cauchy"] < 0.5 * err["l2"]


def test_velocity_term_smooths_noise():
    rng = np.random.default_rng(6)
    frame, pos, _ = synthetic_frame(rng)

    def noisy():
        return HandFrame(
            0.0,
            frame.landmarks_2d + rng.normal(scale=2.0, size=(21, 2)),
            frame.landmarks_3d,
            "right",
            1.0,
            frame.image_size,
        )

    spread = {}
    for beta2 in (0.0, 3e5):
        est = WristEstimator(CAMERA, beta2=beta2)
        ps = np.array([est.estimate(noisy()).position for _ in range(60)])[10:]
        spread[beta2] = ps[:, 2].std()
    assert spread[3e5] < 0.7 * spread[0.0]


def test_behind_the_camera_is_flagged_invalid_and_holds():
    rng = np.random.default_rng(7)
    est = WristEstimator(CAMERA)
    good, pos, _ = synthetic_frame(rng)
    w0 = est.estimate(good)
    assert w0.valid
    kp = HandModel().keypoints(grasp_pose(0.3), random_rotation(rng, 0.3), [0.02, 0.01, -0.5])
    l2 = CAMERA.project(kp)  # the pinhole image of a hand behind the camera
    behind = HandFrame(0.1, l2, kp - kp[0], "right", 1.0, (640, 480))
    w = est.estimate(behind)
    assert not w.valid and "behind" in est.last_error
    np.testing.assert_allclose(w.position, w0.position)
    assert np.all(np.isfinite(w.position)) and np.all(np.isfinite(w.rotation))


def test_degenerate_palm_frame_is_invalid_not_nan():
    est = WristEstimator(CAMERA)
    lm = np.zeros((21, 3))
    lm[1:, 0] = np.linspace(0.01, 0.2, 20)
    frame = HandFrame(0.0, CAMERA.project(lm + [0, 0, 0.5]), lm, "right", 1.0, (640, 480))
    w = est.estimate(frame)
    assert not w.valid and "degenerate palm" in est.last_error
    assert np.all(np.isfinite(w.position))


def test_bad_input_raises_clear_errors():
    est = WristEstimator(CAMERA)
    with pytest.raises(ValueError, match="shape"):
        est.solve(np.zeros((21, 3)), np.zeros((21, 3)))
    with pytest.raises(ValueError, match="NaN"):
        est.solve(np.full((21, 2), np.nan), np.zeros((21, 3)))
    frame, _, _ = synthetic_frame(np.random.default_rng(8))
    other = HandFrame(0.0, frame.landmarks_2d, frame.landmarks_3d, "right", 1.0, (1280, 720))
    with pytest.raises(ValueError, match="rescale the intrinsics"):
        est.estimate(other)
    with pytest.raises(ValueError, match="HandFrame"):
        est.estimate(None)
    with pytest.raises(ValueError, match="loss"):
        WristEstimator(CAMERA, loss="l1")


def test_matching_error_eq5_is_zero_at_the_truth():
    frame, pos, _ = synthetic_frame(np.random.default_rng(9))
    assert matching_error(frame.landmarks_2d, frame.landmarks_3d, pos, CAMERA) < 1e-12
    assert matching_error(frame.landmarks_2d, frame.landmarks_3d, pos + [0, 0, 0.1], CAMERA) > 0.01


def test_the_papers_initial_depth_start_converges_too():
    frame, pos, _ = synthetic_frame(np.random.default_rng(10))
    est = WristEstimator(CAMERA, max_iterations=30, use_linear_init=False)
    sol = est.solve(frame.landmarks_2d, frame.landmarks_3d)
    assert sol.converged and sol.iterations > 2  # it really started at 0.5 m
    assert np.linalg.norm(sol.position - pos) < 1e-9
