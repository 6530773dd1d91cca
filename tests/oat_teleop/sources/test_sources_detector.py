"""HandDetector on real frames: modes, image formats, mirroring, two hands, no hand, bad input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from oat_teleop.sources import DetectorConfig, HandDetector, as_rgb

KEYS = (100, 300, 500)


def _px(a, b) -> float:
    """Median landmark distance [px] between two HandFrames."""
    return float(np.median(np.linalg.norm(a.landmarks_2d - b.landmarks_2d, axis=1)))


@pytest.fixture(scope="module")
def still() -> HandDetector:
    with HandDetector(mode="image") as det:
        yield det


@pytest.fixture(scope="module")
def reference(still, keyframes):
    """IMAGE-mode detections of the unmodified keyframes."""
    return {i: still.detect(img) for i, img in keyframes.items()}


def test_image_mode_finds_the_right_hand_in_every_keyframe(reference) -> None:
    for i, f in reference.items():
        assert f is not None, f"no hand in keyframe {i}"
        assert f.handedness == "right" and f.image_size == (1280, 720)
        assert np.all((f.landmarks_2d >= 0) & (f.landmarks_2d < [1280, 720]))
        assert np.all(f.landmarks_3d[0] == 0.0)  # wrist-relative
        assert 0.07 < np.linalg.norm(f.landmarks_3d[9]) < 0.12  # wrist-middle MCP [m]


def test_bgr_rgba_and_grayscale_input(still, keyframes, reference) -> None:
    rgb = keyframes[200]
    ref = reference[200]
    bgr = np.ascontiguousarray(rgb[:, :, ::-1])
    same = still.detect(bgr, color="bgr")
    np.testing.assert_allclose(same.landmarks_2d, ref.landmarks_2d, atol=1e-9)
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])
    np.testing.assert_allclose(still.detect(rgba).landmarks_2d, ref.landmarks_2d, atol=1e-9)
    # the channel order matters: OpenCV's BGR passed as RGB turns skin blue and the hand is lost
    assert still.detect(bgr) is None
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    for g in (gray, gray[:, :, None]):
        f = still.detect(g)
        print(f"\n[detector] grayscale vs colour: {_px(f, ref):.2f} px median")
        assert f is not None and f.handedness == "right" and _px(f, ref) < 8.0


def test_as_rgb_matches_channel_indexing() -> None:
    """Every accepted layout -> the RGB that plain numpy indexing gives (the reference), as a
    contiguous uint8 array, also from non-contiguous views."""
    rgba = np.random.default_rng(0).integers(0, 256, (37, 53, 4), dtype=np.uint8)
    rgb = rgba[:, :, :3]
    cases = {
        "rgb": (np.ascontiguousarray(rgb), "rgb", rgb),
        "bgr": (np.ascontiguousarray(rgb[:, :, ::-1]), "bgr", rgb),
        "bgr view": (rgb[:, :, ::-1], "bgr", rgb),
        "rgba": (rgba, "rgb", rgb),
        "bgra": (np.ascontiguousarray(rgba[:, :, [2, 1, 0, 3]]), "bgr", rgb),
        "crop": (np.ascontiguousarray(rgb[:, :, ::-1])[1:-1, 2:-2], "bgr", rgb[1:-1, 2:-2]),
        "gray": (rgba[:, :, 0], "rgb", np.repeat(rgba[:, :, :1], 3, axis=2)),
        "gray 1ch": (rgba[:, :, :1], "bgr", np.repeat(rgba[:, :, :1], 3, axis=2)),
    }
    for name, (img, color, want) in cases.items():
        out = as_rgb(img, color)
        assert out.dtype == np.uint8 and out.flags.c_contiguous, name
        np.testing.assert_array_equal(out, want, err_msg=name)


def test_odd_sized_and_downscaled_frames(still, keyframes, reference) -> None:
    rgb, ref = keyframes[300], reference[300]
    crop = rgb[:719, :1279]  # odd width and height, a non-contiguous view
    f = still.detect(crop)
    assert f.image_size == (1279, 719) and _px(f, ref) < 3.0
    small = cv2.resize(rgb, (641, 361), interpolation=cv2.INTER_AREA)  # odd, and not 16:9
    f = still.detect(small)
    scale = np.array([641 / 1280, 361 / 720])
    err = np.median(np.linalg.norm(f.landmarks_2d - ref.landmarks_2d * scale, axis=1))
    print(f"\n[detector] 641x361 vs 1280x720 (scaled): {err:.2f} px median")
    assert f.image_size == (641, 361) and err < 4.0
    with HandDetector(mode="image", detect_width=640) as det:
        f = det.detect(rgb)  # detected at 640x360, reported in the input's pixels
    print(f"[detector] detect_width=640 vs native: {_px(f, ref):.2f} px median")
    assert f.image_size == (1280, 720) and _px(f, ref) < 6.0


def test_mirrored_selfie_images(still, keyframes, reference) -> None:
    rgb, ref = keyframes[400], reference[400]
    flipped = np.ascontiguousarray(rgb[:, ::-1])
    with HandDetector(mode="image", hand="any") as det:
        raw = det.detect(flipped)
    assert raw.handedness == "left", "the Tasks API labels a flipped right hand 'left'"
    assert still.detect(flipped) is None  # so a right-hand detector does not report it
    with HandDetector(mode="image", mirrored=True, hand="right") as det:
        f = det.detect(flipped)
    assert f is not None and f.handedness == "right"
    d2 = _px(f, ref)
    d3 = float(np.median(np.linalg.norm(f.landmarks_3d - ref.landmarks_3d, axis=1)))
    # without negating x the 3D hand would be the mirror image (a left hand)
    d3_raw = float(np.median(np.linalg.norm(raw.landmarks_3d - ref.landmarks_3d, axis=1)))
    print(
        f"\n[detector] mirrored input, un-mirrored: {d2:.2f} px, {d3 * 1000:.1f} mm median "
        f"(3D not un-mirrored: {d3_raw * 1000:.1f} mm)"
    )
    assert d2 < 6.0 and d3 < 0.02 and d3_raw > 2 * d3


def test_two_hands_in_view_picks_the_configured_hand(keyframes) -> None:
    half = cv2.resize(keyframes[500], (640, 360), interpolation=cv2.INTER_AREA)
    both = np.ascontiguousarray(np.hstack([half, half[:, ::-1]]))  # right hand | its mirror
    seen = {}
    for hand in ("right", "left", "any"):
        with HandDetector(mode="image", hand=hand, num_hands=2) as det:
            seen[hand] = det.detect(both)
    r, l, a = seen["right"], seen["left"], seen["any"]
    assert r.handedness == "right" and np.all(r.landmarks_2d[:, 0] < 640)
    assert l.handedness == "left" and np.all(l.landmarks_2d[:, 0] > 640)
    # the two are mirror images: about the same 3D shape with x negated (MediaPipe's 3D is not
    # exactly mirror-symmetric: ~1 cm per landmark)
    d = np.linalg.norm(l.landmarks_3d * [-1, 1, 1] - r.landmarks_3d, axis=1)
    d_raw = np.linalg.norm(l.landmarks_3d - r.landmarks_3d, axis=1)
    assert np.median(d) < 0.02 and np.median(d_raw) > 2 * np.median(d)
    assert a.score == max(r.score, l.score)
    with HandDetector(mode="image", hand="left", num_hands=2) as det:
        assert det.detect(half) is None  # only the right hand in view: no left hand


def test_two_hands_in_a_tracked_stream(keyframes) -> None:
    """VIDEO mode tracks with a 1-hand graph; another hand in view switches to the 2-hand one."""
    halves = [cv2.resize(keyframes[i], (640, 360), interpolation=cv2.INTER_AREA) for i in KEYS]
    one = [np.ascontiguousarray(np.hstack([h, np.zeros_like(h)])) for h in halves]
    two = [np.ascontiguousarray(np.hstack([h, h[:, ::-1]])) for h in halves]  # right | left
    seq = one + two + one  # the left hand enters, then leaves again
    switches = 0
    for hand, side in (("right", 0), ("left", 1)):
        with HandDetector(mode="video", hand=hand, switch_back_frames=2) as det:
            assert det.active_hands == 1
            out = [det.detect(img, t=i / 30) for i, img in enumerate(seq)]
            switches += det.switches
            # right: back to one hand once the left one has left; left: the right hand stays
            # in view, so the 2-hand graph stays in use
            assert det.active_hands == (1 if hand == "right" else 2)
        for i, f in enumerate(out):
            present = side == 0 or len(one) <= i < len(one) + len(two)
            assert (f is not None) == present, f"frame {i}, {hand} hand"
            if f is not None:
                assert f.handedness == hand
                inside = f.landmarks_2d[:, 0] < 640 if side == 0 else f.landmarks_2d[:, 0] > 640
                assert np.all(inside), f"frame {i}: the {hand} hand was taken from the wrong half"
    assert switches >= 1  # at least one of the two runs needed the 2-hand graph
    # without the adaptive graphs the answers are the same
    with HandDetector(mode="video", single_hand_tracking=False) as det:
        assert det.active_hands == 2
        out2 = [det.detect(img, t=i / 30) for i, img in enumerate(seq)]
        assert det.switches == 0
    assert all(f is not None and np.all(f.landmarks_2d[:, 0] < 640) for f in out2)


def test_frames_without_a_hand_are_none(still, keyframes) -> None:
    rng = np.random.default_rng(0)
    assert still.detect(np.full((480, 640, 3), 128, np.uint8)) is None
    assert still.detect(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)) is None
    # in a tracked stream: the hand leaves (blank frames) and comes back
    hand = keyframes[100]
    blank = np.zeros_like(hand)
    seq = [hand] * 3 + [blank] * 3 + [hand] * 3
    with HandDetector(mode="video") as det:
        out = [det.detect(img, t=i / 30) for i, img in enumerate(seq)]
    assert [f is not None for f in out] == [True] * 3 + [False] * 3 + [True] * 3


def test_live_stream_mode_matches_video_mode(keyframes) -> None:
    imgs = [keyframes[i] for i in (0, 100, 200)]
    with HandDetector(mode="live_stream") as live, HandDetector(mode="video") as video:
        for i, img in enumerate(imgs):
            a, b = live.detect(img, t=i / 30), video.detect(img, t=i / 30)
            assert a is not None and a.handedness == "right" and a.t == pytest.approx(i / 30)
            assert _px(a, b) < 1.0


def test_video_mode_accepts_repeated_timestamps(keyframes) -> None:
    with HandDetector(mode="video") as det:
        for _ in range(3):  # MediaPipe needs increasing timestamps; the detector bumps them
            assert det.detect(keyframes[0], t=0.0) is not None
        det.reset()  # a new stream may start its clock again
        assert det.detect(keyframes[0], t=0.0) is not None


def test_bad_input_is_a_clear_error(still) -> None:
    with pytest.raises(ValueError, match="uint8"):
        still.detect(np.zeros((64, 64, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        still.detect(np.zeros((64, 64, 2), np.uint8))
    with pytest.raises(ValueError, match="too small"):
        still.detect(np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(ValueError, match="color must be"):
        as_rgb(np.zeros((64, 64, 3), np.uint8), "hsv")  # type: ignore[arg-type]
    for bad in (
        {"mode": "stream"},
        {"hand": "both"},
        {"num_hands": 0},
        {"min_detection_confidence": 1.5},
        {"detect_width": 8},
    ):
        with pytest.raises(ValueError, match="must be"):
            DetectorConfig(**bad)
    det = HandDetector(mode="image")
    det.close()
    with pytest.raises(RuntimeError, match="closed"):
        det.detect(np.zeros((64, 64, 3), np.uint8))
