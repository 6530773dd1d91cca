"""Wrist-position accuracy and focal self-calibration on synthetic ground truth: paper Table II.

    uv run python -m benchmarks.bench_accuracy [--images N] [--seed S] [--out FILE.md]

Like the paper's FreiHAND test, every image is solved on its own (no temporal prior): random
right or left hands (random grasp closure, palm towards the camera tilted by up to 35 deg, wrist
0.4-0.8 m away) seen by a 640x480 camera whose true focal is 796 px, so that the paper's
uncalibrated guess of 300 px is its 62.3 % error. "Exact labels" are the projections of the model
keypoints and their wrist-relative 3D positions (the paper used FreiHAND's ground-truth labels);
the "noisy" rows add detector-like errors (2D: 1 px, 3D: 3 mm, i.i.d. per landmark).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from mink.lie import SO3

from oat_teleop.calibrate import FocalCalibrator
from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.types import CameraIntrinsics, HandFrame
from oat_teleop.wrist import WristEstimator

TRUE_FOCAL = 300.0 / (1.0 - 0.6231)
CAMERA = CameraIntrinsics(TRUE_FOCAL, TRUE_FOCAL, 320.0, 240.0, 640, 480)
GUESS = CameraIntrinsics.default_guess(640, 480)  # 300 px, principal point at the centre
FACING = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

#: paper Table II (FreiHAND, ground-truth labels): wrist position error [m], calibration error
PAPER = {
    "precise": ("9.502e-7", "0.00 %"),
    "5": ("3.120e-2", "5.47 %"),
    "10": ("6.281e-2", "10.97 %"),
    "20": ("1.291e-1", "20.22 %"),
    "none": ("2.685e-1", "62.31 %"),
    "calib": ("1.336e-1", "14.81 %"),
}


@dataclass
class Sample:
    frame: HandFrame
    noisy: HandFrame
    position: np.ndarray


def make_samples(n: int, seed: int) -> list[Sample]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        hand = "right" if rng.random() < 0.5 else "left"
        axis = rng.normal(size=3)
        rot = SO3.exp(axis / np.linalg.norm(axis) * rng.uniform(0, 0.6)).as_matrix() @ FACING
        z = rng.uniform(0.4, 0.8)
        pos = np.array([rng.uniform(-0.1, 0.1) * z, rng.uniform(-0.05, 0.1) * z, z])
        kp = HandModel(hand).keypoints(grasp_pose(rng.uniform(0, 1)), rot, pos)
        frame = hand_frame_from_keypoints(kp, CAMERA, hand)
        if np.any(frame.landmarks_2d < 0) or np.any(frame.landmarks_2d >= [640, 480]):
            continue  # out of view, like an image without a full hand
        l3 = frame.landmarks_3d + rng.normal(scale=0.003, size=(21, 3))
        noisy = HandFrame(
            0.0,
            frame.landmarks_2d + rng.normal(scale=1.0, size=(21, 2)),
            l3 - l3[0],
            hand,
            1.0,
            frame.image_size,
        )
        out.append(Sample(frame, noisy, pos))
    return out


def wrist_errors(samples: Sequence[Sample], intr: CameraIntrinsics, noisy: bool) -> np.ndarray:
    est = WristEstimator(intr)
    errs = []
    for s in samples:
        est.reset()  # single images: no velocity prior
        w = est.estimate(s.noisy if noisy else s.frame)
        errs.append(np.linalg.norm(w.position - s.position))
    return np.array(errs)


def calibrated_single(samples: Sequence[Sample], noisy: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per image: calibrate the focal from that image alone, then its wrist error."""
    cal = FocalCalibrator(GUESS)
    f_err, p_err = [], []
    for s in samples:
        res = cal.calibrate([s.noisy if noisy else s.frame])
        f_err.append(abs(res.focal_px - TRUE_FOCAL) / TRUE_FOCAL)
        p_err.append(np.linalg.norm(res.positions[0] - s.position))
    return np.array(f_err), np.array(p_err)


def calibrated_window(
    samples: Sequence[Sample], window: int, noisy: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Calibrate on windows of `window` images, then estimate each image with that focal."""
    f_err, p_err = [], []
    cal = FocalCalibrator(GUESS)
    for i in range(0, len(samples) - window + 1, window):
        chunk = samples[i : i + window]
        res = cal.calibrate([s.noisy if noisy else s.frame for s in chunk])
        f_err.append(abs(res.focal_px - TRUE_FOCAL) / TRUE_FOCAL)
        p_err.extend(np.linalg.norm(res.positions - [s.position for s in chunk], axis=1))
    return np.array(f_err), np.array(p_err)


SANITY = "sanity check"
RESULT = "result"


def markdown_section(images: int = 200, seed: int = 0) -> str:
    """Run the benchmark and return its markdown section (a heading, the table, notes)."""
    samples = make_samples(images, seed)
    rows: list[tuple[str, ...]] = []

    def row(name: str, kind: str, key: str | None, p_err: np.ndarray, f_err: float) -> None:
        f_txt = f"{100 * f_err:.2f} %"
        paper = PAPER.get(key, ("-", "-")) if key else ("-", "-")
        rows.append((name, kind, f"{np.mean(p_err):.3e}", f"{np.median(p_err):.3e}", f_txt, *paper))

    # Exact labels: these rows agree with the paper by construction (see the notes) and only
    # check that the code does what the mathematics says.
    row("Exact labels, precise calibration", SANITY, "precise",
        wrist_errors(samples, CAMERA, False), 0.0)  # fmt: skip
    for pct in (5, 10, 20):
        intr = CAMERA.scaled(1.0 + pct / 100)
        row(f"Exact labels, {pct} % focal error (the input)", SANITY, str(pct),
            wrist_errors(samples, intr, False), pct / 100)  # fmt: skip
    g_err = abs(GUESS.fx - TRUE_FOCAL) / TRUE_FOCAL
    row("Exact labels, 300 px guess (62.3 % focal error, the input)", SANITY, "none",
        wrist_errors(samples, GUESS, False), g_err)  # fmt: skip
    f1, p1 = calibrated_single(samples, False)
    row("Exact labels, calibration from one image", SANITY, None, p1, float(np.median(f1)))
    # Detector-like noise: the results. The paper's calibrated row is one real image at a
    # time, so it is compared with our one noisy image at a time, nothing else.
    row("Noisy labels, precise calibration", RESULT, None,
        wrist_errors(samples, CAMERA, True), 0.0)  # fmt: skip
    row("Noisy labels, 300 px guess", RESULT, None, wrist_errors(samples, GUESS, True), g_err)
    f1n, p1n = calibrated_single(samples, True)
    row("Noisy labels, calibration from one image", RESULT, "calib", p1n, float(np.median(f1n)))
    f30, p30 = calibrated_window(samples, 30, True)
    row("Noisy labels, calibration from a window of 30 (no paper counterpart)", RESULT, None,
        p30, float(np.median(f30)))  # fmt: skip

    lines = [
        "## Wrist position accuracy and focal self-calibration (paper Table II)",
        "",
        f"{len(samples)} synthetic single images (hand model, exact intrinsics f = "
        f"{TRUE_FOCAL:.0f} px, 640x480), each solved on its own; `python -m "
        "benchmarks.bench_accuracy`. Wrist error: mean over images [m]. Calibration error: "
        "|f - f_true| / f_true (median over images / windows for the calibrated rows).",
        "Paper columns: FreiHAND with its ground-truth labels.",
        "",
        "| Setting | Kind | Wrist error, mean (m) | Wrist error, median (m) | Calibration error "
        "| Paper: wrist error (m) | Paper: calibration error |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {' | '.join(r)} |" for r in rows]
    lines += [
        "",
        f"Notes. *{SANITY}*: the row agrees with the paper (or not) by construction, not as a "
        "finding. With exact labels the Eq. 2 solve is exact to round-off (the paper's 9.5e-7 m "
        "is presumably its solver tolerance); the focal-error rows take the calibration error "
        "as their input, and a focal scaled by 1+e scales the depth by 1+e, so their wrist "
        "error is e times the hands' depth: the 3 / 6 / 12 cm match with the paper follows from "
        "the 0.4-0.8 m depths this benchmark chose (mean 0.6 m), and the 300 px row from the "
        "true focal chosen to make the guess 62.3 % off. On exact labels one image determines "
        "the focal exactly. "
        f"*{RESULT}*: detector-like noise on the labels. The paper's calibrated row (FreiHAND, "
        "one real image at a time) is compared only with ours on one noisy image at a time; "
        "our noise model is i.i.d. (1 px, 3 mm), not FreiHAND's label errors, so that row "
        "is a like-for-like protocol, not like-for-like data: its figure moves with the noise "
        "level we chose, and closeness to the paper's says nothing about FreiHAND's errors. "
        "One image is a weak "
        "calibration (f is seen only through perspective, second order in the hand's depth "
        "extent; see `oat_teleop/calibrate.py`): the mean is dominated by images whose focal "
        "runs away. A window of frames with varied hand orientations pins it down; the paper "
        "has no such row.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", help="also write the markdown section to this file")
    args = ap.parse_args(argv)
    md = markdown_section(args.images, args.seed)
    print(md)
    if args.out:
        with open(args.out, "w") as f:
            f.write(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
