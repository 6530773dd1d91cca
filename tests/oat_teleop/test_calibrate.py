import numpy as np
import pytest
from oat_method_helpers import CAMERA, FACING, TRUE_FOCAL_PX, synthetic_frame

from oat_teleop.calibrate import FocalCalibrator, calibrate_focal
from oat_teleop.hand_model import HandModel, HandPose, hand_frame_from_keypoints
from oat_teleop.types import CameraIntrinsics, HandFrame

GUESS = CameraIntrinsics.default_guess(640, 480)  # 300 px: 62.3 % below the truth


def noisy(frame: HandFrame, rng, px: float, m: float) -> HandFrame:
    l3 = frame.landmarks_3d + rng.normal(scale=m, size=(21, 3))
    l2 = frame.landmarks_2d + rng.normal(scale=px, size=(21, 2))
    return HandFrame(frame.t, l2, l3 - l3[0], frame.handedness, 1.0, frame.image_size)


def rel_err(f: float) -> float:
    return abs(f - TRUE_FOCAL_PX) / TRUE_FOCAL_PX


def test_the_guess_is_the_papers_62_percent_case():
    assert rel_err(GUESS.fx) == pytest.approx(0.6231, abs=1e-4)


def test_one_noise_free_image_recovers_focal_and_position_exactly():
    frame, pos, _ = synthetic_frame(np.random.default_rng(0))
    res = calibrate_focal([frame], GUESS)
    assert res.success and rel_err(res.focal_px) < 1e-6
    np.testing.assert_allclose(res.positions[0], pos, atol=1e-6)


def test_window_with_detector_noise_beats_the_paper():
    rng = np.random.default_rng(1)
    frames = [noisy(synthetic_frame(rng)[0], rng, 0.5, 0.001) for _ in range(30)]
    res = FocalCalibrator(GUESS).calibrate(frames)
    single = [rel_err(calibrate_focal([f], GUESS).focal_px) for f in frames[:10]]
    print(
        f"window of 30: {100 * rel_err(res.focal_px):.2f} % ({res.summary()}); "
        f"single images: median {100 * np.median(single):.1f} %"
    )
    assert rel_err(res.focal_px) < 0.03  # paper, one image and exact labels: 14.8 %
    assert res.observable
    # the reported uncertainty is honest: the error is within 3 sigma
    assert abs(res.focal_px - TRUE_FOCAL_PX) < 3 * res.focal_std_px + 1.0


def test_wrong_landmark_scale_moves_depth_not_focal():
    rng = np.random.default_rng(2)
    pairs = [synthetic_frame(rng) for _ in range(5)]
    scaled = [
        HandFrame(f.t, f.landmarks_2d, 1.1 * f.landmarks_3d, "right", 1.0, f.image_size)
        for f, _, _ in pairs
    ]
    res = FocalCalibrator(GUESS).calibrate(scaled)
    assert rel_err(res.focal_px) < 1e-6
    np.testing.assert_allclose(res.positions, 1.1 * np.array([p for _, p, _ in pairs]), atol=1e-6)


def test_flat_fronto_parallel_hand_is_reported_unobservable():
    kp = HandModel().keypoints(HandPose(), FACING, [0.02, 0.0, 0.5])  # planar hand, no tilt
    frame = hand_frame_from_keypoints(kp, CAMERA, "right")
    rng = np.random.default_rng(3)
    res = calibrate_focal([noisy(frame, rng, 0.5, 0.0005)], GUESS)
    assert not res.observable
    assert res.focal_depth_correlation > 0.99 or res.condition_number > 1e4
    # an unobservable focal is never handed out as the answer: the initial camera is kept
    assert res.intrinsics == GUESS and res.estimate.fx == res.focal_px
    assert "not used, keeping f = 300.0 px" in res.summary()


def test_principal_point_from_a_window():
    rng = np.random.default_rng(4)
    frames = [synthetic_frame(rng)[0] for _ in range(10)]
    off = CameraIntrinsics(500.0, 500.0, 300.0, 260.0, 640, 480)
    res = FocalCalibrator(off, estimate_principal_point=True).calibrate(frames)
    assert rel_err(res.focal_px) < 1e-5
    assert res.estimate.cx == pytest.approx(320.0, abs=1e-3)
    assert res.estimate.cy == pytest.approx(240.0, abs=1e-3)


def test_sliding_window_and_bad_input():
    rng = np.random.default_rng(5)
    cal = FocalCalibrator(GUESS, max_frames=4)
    for _ in range(6):
        cal.add(synthetic_frame(rng)[0])
    assert cal.calibrate().num_frames == 4
    cal.reset()
    with pytest.raises(ValueError, match="at least one"):
        cal.calibrate()
    f, _, _ = synthetic_frame(rng)
    big = HandFrame(0.0, f.landmarks_2d, f.landmarks_3d, "right", 1.0, (1280, 720))
    with pytest.raises(ValueError, match="image_size"):
        cal.calibrate([big])
    with pytest.raises(ValueError, match="loss"):
        FocalCalibrator(GUESS, loss="l0")
