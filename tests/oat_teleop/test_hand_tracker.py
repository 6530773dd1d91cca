"""Two hands from one camera: real MediaPipe reports both hands of a two-hand image, and the
tracker keeps each hand in its slot when the hands cross, labels flip and hands drop out.

The hands are real: a frame of the real right-hand video, and its mirror image (a left hand).
The crossing sequences move the real landmarks along known paths, so which hand is which is
known by construction (the ground truth), independently of the tracker.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from oat_teleop.hand_tracker import HandTracker, TrackerConfig, hand_size
from oat_teleop.sources.detector import HandDetector
from oat_teleop.types import WRIST, HandFrame

KEYFRAME = 200


@pytest.fixture(scope="module")
def two_hand_image(human_hand_video) -> tuple[np.ndarray, int]:
    """(image with the real right hand on the left half and its mirror on the right, width)."""
    cap = cv2.VideoCapture(str(human_hand_video))
    cap.set(cv2.CAP_PROP_POS_FRAMES, KEYFRAME)
    ok, bgr = cap.read()
    cap.release()
    assert ok
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    w = rgb.shape[1]
    # The hand crop: the middle 640 columns of the 1280 frame, then its horizontal mirror.
    crop = rgb[:, w // 4 : 3 * w // 4]
    return np.concatenate([crop, crop[:, ::-1]], axis=1), crop.shape[1]


@pytest.fixture(scope="module")
def real_hands(two_hand_image) -> list[HandFrame]:
    image, _ = two_hand_image
    with HandDetector(mode="image", num_hands=2) as det:
        frames = det.detect_all(image)
    return frames


def test_mediapipe_reports_both_hands_with_their_handedness(real_hands, two_hand_image) -> None:
    _, half = two_hand_image
    assert len(real_hands) == 2, [f.handedness for f in real_hands]
    by_label = {f.handedness: f for f in real_hands}
    assert set(by_label) == {"left", "right"}
    # The real right hand is in the left half, its mirror (a left hand) in the right half.
    assert by_label["right"].landmarks_2d[:, 0].max() < half
    assert by_label["left"].landmarks_2d[:, 0].min() > half
    # Mirror images: the two hands' 3D shapes are reflections of each other (x -> -x).
    mirrored = by_label["left"].landmarks_3d * np.array([-1.0, 1.0, 1.0])
    assert np.abs(mirrored - by_label["right"].landmarks_3d).max() < 0.02


def _moved(frame: HandFrame, wrist: np.ndarray, t: float, label: str, score: float) -> HandFrame:
    lm = frame.landmarks_2d - frame.landmarks_2d[WRIST] + wrist
    return dataclasses.replace(frame, landmarks_2d=lm, t=t, handedness=label, score=score)


def _crossing(real_hands, n: int = 60, flips=(), same=(), drop_right=(), drop_left=(), seed=0):
    """Frames of two hands crossing (right hand from x=300 to 1000 px, the left hand back),
    with the labels swapped at frames `flips`, both labelled "left" at `same`, and a hand
    missing at `drop_*`; each item: (detections in random order, {slot: true wrist or None})."""
    rng = np.random.default_rng(seed)
    by_label = {f.handedness: f for f in real_hands}
    out = []
    for k in range(n):
        s = k / (n - 1)
        true = {
            "right": np.array([300 + 700 * s, 360 + 30 * np.sin(3 * s)]),
            "left": np.array([1000 - 700 * s, 380 - 30 * np.sin(3 * s)]),
        }
        dets, truth = [], {"left": None, "right": None}
        for slot in ("left", "right"):
            if (slot == "right" and k in drop_right) or (slot == "left" and k in drop_left):
                continue
            label = slot
            if k in flips:
                label = "left" if slot == "right" else "right"
            if k in same:
                label = "left"
            dets.append(_moved(by_label[slot], true[slot], k / 30, label, rng.uniform(0.8, 1.0)))
            truth[slot] = true[slot]
        rng.shuffle(dets)
        out.append((dets, truth))
    return out


def _errors(sequence, assign) -> int:
    """Frames where a slot got the other hand (or lost a hand that was there)."""
    wrong = 0
    for dets, truth in sequence:
        out = assign(dets)
        for slot, wrist in truth.items():
            got = out.get(slot)
            if wrist is None:
                wrong += got is not None and got.handedness != slot
                continue
            wrong += got is None or np.linalg.norm(got.landmarks_2d[WRIST] - wrist) > 1e-6
    return wrong


def _by_label(dets):
    out = {}
    for d in sorted(dets, key=lambda d: d.score):
        out[d.handedness] = d
    return out


def test_crossing_with_label_flips_and_dropouts_keeps_each_hand_in_its_slot(real_hands) -> None:
    seq = _crossing(
        real_hands,
        flips=range(24, 34),  # the labels swap while the hands pass each other
        same=range(34, 37),  # then both are called "left"
        drop_right=range(40, 45),  # the right hand is lost for 5 frames
        drop_left=(10, 11, 12, 29, 30),  # the left hand for 3, then 2 at the crossing
    )
    tracker = HandTracker()
    assert _errors(seq, tracker.update) == 0
    assert tracker.relabelled == 10 * 2 + 3 - 2  # every wrong label was corrected
    # The test can fail: trusting the labels gets these frames wrong.
    assert _errors(seq, _by_label) >= 20


def test_a_hand_back_after_a_long_dropout_is_assigned_by_its_label(real_hands) -> None:
    """After more than max_missed frames the old track is gone; the returning hand appears
    far from where it left (it moved while out of view) and still gets its own slot."""
    seq = _crossing(real_hands, drop_right=range(5, 45))  # lost for 40 frames
    tracker = HandTracker(TrackerConfig(max_missed=10))
    assert _errors(seq, tracker.update) == 0


def test_one_hand_reported_twice_counts_once(real_hands) -> None:
    right = next(f for f in real_hands if f.handedness == "right")
    twin = dataclasses.replace(
        right, landmarks_2d=right.landmarks_2d + 2.0, handedness="left", score=right.score - 0.1
    )
    out = HandTracker().update([twin, right])
    assert out["right"] is right and out["left"] is None


def test_the_hand_left_in_view_keeps_its_slot_when_it_speeds_up(real_hands) -> None:
    """The right hand is lowered out of view (its track expires); the left hand, alone, rests
    and then starts a fast reach (its wrist leaves the constant-velocity prediction by
    several tenths of a hand per frame), its label flipping for 3 frames on the way: every
    frame goes to the left slot. (A free slot that cost nothing pulled the accelerating hand
    into the right arm's slot, which then followed the wrong hand.)"""
    by_label = {f.handedness: f for f in real_hands}
    left = by_label["left"]
    tracker = HandTracker()
    size = hand_size(left)
    start = np.array([900.0, 380.0])
    wrong = 0
    for k in range(40):
        dets = []
        if k < 5:  # both hands in view at first
            dets.append(_moved(by_label["right"], np.array([300.0, 360.0]), k / 30, "right", 0.9))
        s = max(0, k - 20)  # at rest, then accelerating: 0.12 hand sizes per frame^2
        wrist = start - np.array([0.06 * size * s * s, 0.0])
        label = "right" if k in (30, 31, 32) else "left"
        dets.append(_moved(left, wrist, k / 30, label, 0.95))
        out = tracker.update(dets)
        got = out["left"]
        wrong += got is None or np.linalg.norm(got.landmarks_2d[WRIST] - wrist) > 1e-6
        wrong += k >= 5 and out["right"] is not None
    assert wrong == 0
