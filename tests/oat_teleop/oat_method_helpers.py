"""Ground-truth helpers for the OAT-method tests (imported by the test modules)."""

from __future__ import annotations

import numpy as np
from mink.lie import SO3

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.types import CameraIntrinsics, HandFrame

# The paper's 'no calibration' case: a 62.31 % focal error for the 300 px guess.
TRUE_FOCAL_PX = 300.0 / (1.0 - 0.6231)
CAMERA = CameraIntrinsics(TRUE_FOCAL_PX, TRUE_FOCAL_PX, 320.0, 240.0, 640, 480)


def random_rotation(rng: np.random.Generator, max_angle: float = np.pi) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return SO3.exp(axis * rng.uniform(0.0, max_angle)).as_matrix()


# camera_R_hand of a palm facing the camera, fingers up in the image: hand x = -camera y,
# hand z (out of the palm) = -camera z, y = z x x.
FACING = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def facing_camera(rng: np.random.Generator, max_tilt: float = 0.6) -> np.ndarray:
    """A palm roughly facing the camera, tilted by up to max_tilt [rad]."""
    return random_rotation(rng, max_tilt) @ FACING


def synthetic_frame(
    rng: np.random.Generator,
    camera: CameraIntrinsics = CAMERA,
    handedness: str = "right",
    closure: float | None = None,
    depth: tuple[float, float] = (0.4, 0.8),
) -> tuple[HandFrame, np.ndarray, np.ndarray]:
    """(frame, true wrist position, true camera_R_hand) of a random hand in view."""
    closure = rng.uniform(0, 1) if closure is None else closure
    z = rng.uniform(*depth)
    pos = np.array([rng.uniform(-0.1, 0.1) * z, rng.uniform(-0.08, 0.08) * z, z])
    rot = facing_camera(rng)
    kp = HandModel(handedness).keypoints(grasp_pose(closure), rot, pos)
    return hand_frame_from_keypoints(kp, camera, handedness), pos, rot
