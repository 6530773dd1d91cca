"""The 2D-consistent 3D hand (oat_teleop.refit) against ground truth from the hand model."""

import dataclasses

import numpy as np
import pytest
from oat_method_helpers import FACING, random_rotation
from scipy.spatial.transform import Rotation

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.refit import HandRefit, HandShape
from oat_teleop.sources.synthetic import DetectorErrors, ErrorModel
from oat_teleop.types import CameraIntrinsics, HandFrame
from oat_teleop.wrist import WristEstimator, palm_rotation

CAM = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)  # the synthetic operator's camera


def _hand(rng, handedness="right", max_tilt=1.1, scale=1.0):
    """(true camera-frame keypoints, true camera_R_hand) of a random hand in view."""
    z = rng.uniform(0.35, 0.7)
    pos = np.array([rng.uniform(-0.08, 0.08) * z, rng.uniform(-0.06, 0.06) * z, z])
    rot = random_rotation(rng, max_tilt) @ FACING
    pose = grasp_pose(rng.uniform(0, 1), scale=scale, spread=rng.uniform(0, 0.2))
    return HandModel(handedness).keypoints(pose, rot, pos), rot


def _detected(rng, kp, rot, handedness, errors):
    l2, l3 = DetectorErrors(errors, rng).apply(kp, rot, CAM)
    return HandFrame(0.0, l2, l3, handedness, 1.0, (CAM.width, CAM.height))


def _exact_2d_refit(rng, handedness, errors):
    """(refit, true keypoints, detector's 3D) for exact 2D with the detector's 3D as prior."""
    refit = HandRefit(CAM, pixel_sigma=1e-4, max_iterations=40, rigid_iterations=10, tolerance=1e-9)
    kp, rot = _hand(rng, handedness, max_tilt=0.6)
    noisy = _detected(rng, kp, rot, handedness, errors)
    exact = hand_frame_from_keypoints(kp, CAM, handedness)
    frame = HandFrame(0.0, exact.landmarks_2d, noisy.landmarks_3d, handedness, 1.0, (640, 480))
    start = WristEstimator(CAM, refit=False, beta2=0.0).solve(
        frame.landmarks_2d, frame.landmarks_3d
    )
    res = refit.fit(frame, palm_rotation(frame.landmarks_3d, handedness), start.position)
    return res, kp, noisy.landmarks_3d


@pytest.mark.parametrize("handedness", ["right", "left"])
def test_refit_recovers_the_true_hand_from_exact_2d_within_1mm(handedness):
    """Exact 2D; the detector's 3D rotated (13 deg median), resized (+-6.5 %, plus the tilt
    shrink) but with its articulation right, as start and prior: every landmark of the refit
    within 1 mm of the truth, where the detector's hand is centimetres off. (With the
    articulation wrong too, see the next test.)"""
    rng = np.random.default_rng(7)
    errors = dataclasses.replace(
        ErrorModel(), bone_error_rad=0.0, shape_bias_m=0.0, shape_noise_m=0.0
    )
    worst, detector_worst = [], []
    for _ in range(20):
        res, kp, det = _exact_2d_refit(rng, handedness, errors)
        worst.append(np.abs(res.landmarks_3d + res.position - kp).max())
        detector_worst.append(np.abs(det - (kp - kp[0])).max())
    assert max(worst) < 1e-3, f"worst landmark error {1e3 * max(worst):.2f} mm"
    assert np.median(detector_worst) > 0.01  # the prior really was wrong


def test_under_the_realistic_prior_exact_2d_fixes_wrist_and_palm_within_1mm():
    """With the full realistic 3D error as prior, the wrist and the palm (rigid, seen in
    perspective) are still exact; a finger bone's depth sign is ambiguous in 2D (either
    branch reprojects exactly), so the prior picks the branch and fingertips can be off."""
    rng = np.random.default_rng(8)
    palm = [0, 1, 5, 9, 13, 17]
    palm_err, wrist_err = [], []
    for _ in range(20):
        res, kp, _ = _exact_2d_refit(rng, "right", ErrorModel())
        palm_err.append(np.abs(res.landmarks_3d[palm] + res.position - kp[palm]).max())
        wrist_err.append(np.linalg.norm(res.position - kp[0]))
    # a few stay in a local minimum (a bone across its branch point drags the palm)
    assert np.median(palm_err) < 1e-3
    assert np.mean(np.array(wrist_err) < 1e-3) >= 0.85


def test_refit_beats_plain_eq2_under_the_realistic_error_model():
    """300 independent images (palms tilted up to 63 deg) through the realistic detector
    error model: the refit halves plain Eq. 2's wrist error, median and p90."""
    rng = np.random.default_rng(11)
    plain_est = WristEstimator(CAM, refit=False, beta2=0.0)
    refit_est = WristEstimator(CAM, refit=True, beta2=0.0)
    plain, refit = [], []
    for _ in range(300):
        kp, rot = _hand(rng)
        frame = _detected(rng, kp, rot, "right", ErrorModel())
        for est, out in ((plain_est, plain), (refit_est, refit)):
            est.reset()  # independent images: no temporal prior
            w = est.estimate(frame)
            out.append(np.linalg.norm(w.position - kp[0]) if w.valid else np.inf)
    med_p, med_r = np.median(plain), np.median(refit)
    p90_p, p90_r = np.percentile(plain, 90), np.percentile(refit, 90)
    assert med_r < 0.5 * med_p, f"median {1e3 * med_r:.1f} vs plain {1e3 * med_p:.1f} mm"
    assert p90_r < 0.5 * p90_p, f"p90 {1e3 * p90_r:.1f} vs plain {1e3 * p90_p:.1f} mm"


def test_a_wrong_hand_size_scales_the_depth():
    """The refit's depth comes from the operator's bone lengths: a 10 % too big assumed hand
    puts an exactly seen hand 10 % farther."""
    rng = np.random.default_rng(3)
    kp, rot = _hand(rng, max_tilt=0.4)
    frame = hand_frame_from_keypoints(kp, CAM, "right")
    big = HandRefit(CAM, HandShape.from_model(1.1), pixel_sigma=1e-4, max_iterations=30)
    res = big.fit(frame, rot, kp[0])
    np.testing.assert_allclose(res.position, 1.1 * kp[0], rtol=2e-3)


def _kabsch_errors(true_local, det):
    """(rotation error [deg], shape rms [m], scale ratio) of a detector hand against the true
    one, both wrist-relative: scipy's rotation alignment, the scale by least squares."""
    a, b = det - det.mean(0), true_local - true_local.mean(0)
    scale = np.sqrt((a * a).sum() / (b * b).sum())
    rot, _ = Rotation.align_vectors(b, a / scale)
    resid = rot.apply(a / scale) - b
    return np.degrees(rot.magnitude()), np.sqrt((resid * resid).sum(1).mean()), scale


def test_the_realistic_error_model_matches_the_measured_mediapipe_figures():
    """Issue 13's figures for MediaPipe on real photos: rotation error 13 deg median (p90 24),
    shape 15 mm rms after removing scale and rotation, size ratio p10 0.94 / p90 1.11; palms
    tilted 55-63 deg: 6-24 % too small and 20-52 deg rotated. (The size here is the rms-size
    ratio, which the shape error inflates by ~1 %.)"""
    rng = np.random.default_rng(5)
    rows, tilted = [], []
    for _ in range(400):
        kp, rot = _hand(rng, max_tilt=0.5)
        frame = _detected(rng, kp, rot, "right", ErrorModel())
        rows.append(_kabsch_errors(kp - kp[0], frame.landmarks_3d))
    for _ in range(100):
        kp, rot = _hand(rng, max_tilt=0.1)
        # tilt the palm by 55-63 deg out of the image plane, about the hand's x axis
        tilt = Rotation.from_rotvec(rot[:, 0] * np.deg2rad(rng.uniform(55, 63))).as_matrix()
        kp = (kp - kp[0]) @ tilt.T + kp[0]
        frame = _detected(rng, kp, tilt @ rot, "right", ErrorModel())
        tilted.append(_kabsch_errors(kp - kp[0], frame.landmarks_3d))
    rot_err, shape, scale = np.array(rows).T
    assert 11.0 < np.median(rot_err) < 15.0
    assert 20.0 < np.percentile(rot_err, 90) < 28.0
    assert 0.012 < np.sqrt(np.mean(shape**2)) < 0.018
    assert 0.92 < np.percentile(scale, 10) < 0.97 and 1.08 < np.percentile(scale, 90) < 1.16
    t_rot, _, t_scale = np.array(tilted).T
    assert 15.0 < np.median(t_rot) < 50.0
    assert np.median(t_scale) < 0.97  # shrunk on top of the size error
