"""MediaPipe end to end on the real right-hand video (one pass per session, see conftest.py).

Figures are printed (run with -s) and bounded. Intrinsics: the video's camera is unknown, so the
paper's uncalibrated guess (300 px focal, centred principal point) is used, as the pipeline does.
"""

from __future__ import annotations

import numpy as np
import pytest

from oat_teleop import wrist
from oat_teleop.types import CameraIntrinsics, HandFrame


def _detected(run) -> list[HandFrame]:
    return [f for f in run.frames if f is not None]


def test_a_right_hand_in_at_least_95_percent_of_frames(video_run) -> None:
    n, hits = len(video_run.frames), len(_detected(video_run))
    rate = hits / n
    print(f"\n[video] {hits}/{n} frames with a hand ({rate:.1%}); {video_run.seconds:.1f} s")
    assert n == 311  # 621 frames at stride 2
    assert rate >= 0.95
    labels = {f.handedness for f in _detected(video_run)}
    assert labels == {"right"}, f"the real right hand was reported as {labels}"


def test_landmarks_inside_the_image_and_metric(video_run) -> None:
    w, h = video_run.image_size
    assert (w, h) == (1280, 720)
    frames = _detected(video_run)
    uv = np.stack([f.landmarks_2d for f in frames])  # (n, 21, 2) px
    assert np.all(uv[..., 0] >= 0) and np.all(uv[..., 0] < w)
    assert np.all(uv[..., 1] >= 0) and np.all(uv[..., 1] < h)
    xyz = np.stack([f.landmarks_3d for f in frames])  # (n, 21, 3) m, wrist-relative
    assert np.all(xyz[:, 0] == 0.0)
    # wrist -> middle MCP, an adult's palm length: ~8-11 cm (MediaPipe's metric hand model)
    palm = np.linalg.norm(xyz[:, 9], axis=1)
    print(f"\n[video] wrist-middle MCP {np.median(palm) * 100:.1f} cm median")
    assert 0.07 < np.median(palm) < 0.12
    assert all(f.image_size == (w, h) and 0.5 <= f.score <= 1.0 for f in frames)


def _wrist_track(video_run):
    k = CameraIntrinsics.default_guess(*video_run.image_size)
    est = wrist.WristEstimator(k)
    poses, eq5, px = [], [], []
    for f in _detected(video_run):
        pose = est.estimate(f)
        proj = k.project(f.landmarks_3d + pose.position)  # (21, 2) px
        err = np.linalg.norm(f.landmarks_2d - proj, axis=1)  # (21,) px
        poses.append(pose)
        px.append(err.mean())
        # paper Eq. 5: sum_i ||u_i - pi(v_i + p)|| / sum_i ||u_i||
        eq5.append(err.sum() / np.linalg.norm(f.landmarks_2d, axis=1).sum())
    return k, est, poses, np.array(eq5), np.array(px)


def test_wrist_pose_reprojects_onto_the_detections(video_run) -> None:
    k, est, poses, eq5, px = _wrist_track(video_run)
    valid = np.array([p.valid for p in poses])
    print(
        f"\n[video] Eq. 5 error per frame: median {np.median(eq5):.4f}, p95 "
        f"{np.percentile(eq5, 95):.4f}, max {eq5.max():.4f}; mean reprojection "
        f"{np.median(px):.1f} px median, {np.percentile(px, 95):.1f} px p95; "
        f"{valid.mean():.1%} valid; wrist depth {np.median([p.position[2] for p in poses]):.2f} m"
    )
    assert valid.mean() >= 0.99
    # the estimator's own Eq. 5 agrees with the one computed here
    f0 = next(f for f in video_run.frames if f is not None)
    p0 = wrist.WristEstimator(k).estimate(f0).position
    np.testing.assert_allclose(
        wrist.matching_error(f0.landmarks_2d, f0.landmarks_3d, p0, k), eq5[0], rtol=1e-6
    )
    # measured here: median 0.0216, p95 0.0295, max 0.0458; 16.9 px median, 22.6 px p95
    assert np.median(eq5) < 0.03 and np.percentile(eq5, 95) < 0.04 and eq5.max() < 0.06
    assert np.median(px) < 22.0 and np.percentile(px, 95) < 30.0
    for p in poses:  # rotations are rotations
        np.testing.assert_allclose(p.rotation.T @ p.rotation, np.eye(3), atol=1e-9)
        assert np.linalg.det(p.rotation) == pytest.approx(1.0, abs=1e-9)
    # in front of the camera at a plausible distance for the 300 px focal guess
    z = np.array([p.position[2] for p in poses])
    assert np.all(z > 0.05) and np.all(z < 3.0)


def test_wrist_jitter_frame_to_frame(video_run) -> None:
    _, _, poses, _, _ = _wrist_track(video_run)
    idx = np.array([i for i, f in zip(video_run.indices, video_run.frames, strict=True) if f])
    pos = np.stack([p.position for p in poses])  # (n, 3) m
    consecutive = np.diff(idx) == 2  # neighbours in the strided stream (1/15 s apart)
    step = np.linalg.norm(np.diff(pos, axis=0), axis=1)[consecutive]  # (m,) m
    # jitter: the second difference (what a constant-velocity motion does not explain)
    acc = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=1)
    acc = acc[consecutive[1:] & consecutive[:-1]]
    uv = np.stack([f.landmarks_2d[0] for f in _detected(video_run)])  # wrist px
    uv_acc = np.linalg.norm(uv[2:] - 2 * uv[1:-1] + uv[:-2], axis=1)
    uv_acc = uv_acc[consecutive[1:] & consecutive[:-1]]
    rot = [p.rotation for p in poses]
    ang = np.array(
        [
            np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))
            for a, b in zip(rot[:-1], rot[1:], strict=True)
        ]
    )[consecutive]
    print(
        f"\n[video] wrist step per 1/15 s: median {np.median(step) * 1000:.1f} mm, p95 "
        f"{np.percentile(step, 95) * 1000:.1f} mm, max {step.max() * 1000:.1f} mm; jitter "
        f"(2nd difference) median {np.median(acc) * 1000:.1f} mm, p95 "
        f"{np.percentile(acc, 95) * 1000:.1f} mm; wrist pixel jitter median "
        f"{np.median(uv_acc):.1f} px; rotation step median {np.degrees(np.median(ang)):.1f} deg, "
        f"p95 {np.degrees(np.percentile(ang, 95)):.1f} deg"
    )
    # measured here: step 3.4 / 21.1 mm (median / p95), 2nd difference 5.0 / 30.4 mm, wrist
    # pixel jitter 2.1 px, rotation step 2.4 / 14.5 deg (the hand moves: these include motion)
    assert np.median(step) < 0.006 and np.percentile(step, 95) < 0.035
    assert np.median(acc) < 0.008 and np.percentile(acc, 95) < 0.045
    assert np.median(uv_acc) < 4.0
    assert np.degrees(np.median(ang)) < 4.0 and np.degrees(np.percentile(ang, 95)) < 20.0
