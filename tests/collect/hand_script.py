"""A scripted human hand written as a real replay file (`replay:PATH`): the hand model's
keypoints at known wrist positions, projected with known intrinsics, so the wrist motion the
OAT pipeline is fed is known exactly (a module of its own, like `x_display.py`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.sources import Recorder
from oat_teleop.types import CameraIntrinsics, HandFrame

CAMERA = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
# camera_R_hand of a palm facing the camera (the camera below the hand looks up at the palm):
# hand x = -camera y, hand z (out of the palm) = -camera z.
PALM_TO_CAMERA = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
HOME = np.array([0.0, 0.0, 0.45])  # wrist in the camera frame [m]
FPS = 30.0


def path_through(waypoints: list[tuple[np.ndarray, int, int]]) -> np.ndarray:
    """(N, 3) wrist positions: from HOME, for each (position, move frames, hold frames) a
    straight move there in `move` frames, then `hold` frames still."""
    out, at = [], HOME.copy()
    for goal, move, hold in waypoints:
        goal = np.asarray(goal, float)
        out += [at + (goal - at) * (k + 1) / move for k in range(move)]
        out += [goal] * hold
        at = goal
    return np.array(out)


def write_replay(
    path: Path,
    wrists: np.ndarray,
    closure: float = 0.2,
    rotations: np.ndarray | None = None,
    noise: tuple[float, float] = (0.0, 0.0),
) -> Path:
    """A replay of one right hand at `wrists` (N, 3), 30 Hz, palm to the camera (or turned by
    camera_R_hand `rotations` (N, 3, 3)), recorded with `CAMERA`; the landmarks are exact, or
    with i.i.d. Gaussian `noise` (2D [px], 3D [m]) as a detector's."""
    model = HandModel("right")
    pose = grasp_pose(closure)
    rng = np.random.default_rng(0)
    with Recorder(path, source="scripted hand", intrinsics=CAMERA, image_size=(640, 480)) as rec:
        for k, p in enumerate(wrists):
            rot = PALM_TO_CAMERA if rotations is None else rotations[k]
            kp = model.keypoints(pose, rot, p)
            f = hand_frame_from_keypoints(kp, CAMERA, "right", t=k / FPS)
            if any(noise):
                l2 = f.landmarks_2d + rng.normal(scale=noise[0], size=(21, 2))
                l3 = f.landmarks_3d + rng.normal(scale=noise[1], size=(21, 3))
                f = HandFrame(f.t, l2, l3 - l3[0], "right", 1.0, f.image_size)
            rec.write(f, t=k / FPS)
    return path
