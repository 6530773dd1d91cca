"""Plain typed values that flow between the pipeline stages (see docs/architecture.md).

Units: metres, radians, seconds. Camera frame: OpenCV (x right, y down, z forward).
Robot base frame: z up. Landmarks follow MediaPipe's 21-point order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Handedness = Literal["left", "right"]

# MediaPipe landmark indices.
WRIST = 0
THUMB = (1, 2, 3, 4)
INDEX = (5, 6, 7, 8)
MIDDLE = (9, 10, 11, 12)
RING = (13, 14, 15, 16)
PINKY = (17, 18, 19, 20)
FINGERS = {"thumb": THUMB, "index": INDEX, "middle": MIDDLE, "ring": RING, "pinky": PINKY}
PALM = (0, 5, 9, 13, 17)  # wrist + the four MCP joints: the landmarks of the palm plane


def all_finite(x: NDArray) -> bool:
    """Every entry of the float array finite. A finite sum proves it (NaN and inf propagate);
    only an overflowing sum of huge finite values needs the elementwise test. ~3x cheaper per
    frame than isfinite + all on the small arrays of the pipeline."""
    return math.isfinite(x.sum()) or bool(np.isfinite(x).all())


def _as_finite(name: str, value: NDArray, shape: tuple[int, ...]) -> NDArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not all_finite(arr):
        raise ValueError(f"{name} contains NaN or inf; drop the frame instead of passing it on")
    arr = arr.copy()
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class HandFrame:
    """One hand detection.

    Attributes:
        t: capture time [s], monotonic.
        landmarks_2d: (21, 2) pixel coordinates (u right, v down).
        landmarks_3d: (21, 3) metres, wrist-relative (landmark 0 at the origin), camera axes.
        handedness: the operator's anatomical hand, after any mirroring is undone.
        score: detector confidence in [0, 1].
        image_size: (width, height) of the image the landmarks refer to [px].
    """

    t: float
    landmarks_2d: NDArray
    landmarks_3d: NDArray
    handedness: Handedness
    score: float
    image_size: tuple[int, int]

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "landmarks_2d", _as_finite("landmarks_2d", self.landmarks_2d, (21, 2))
        )
        l3 = _as_finite("landmarks_3d", self.landmarks_3d, (21, 3))
        if np.linalg.norm(l3[WRIST]) > 1e-6:
            raise ValueError(
                "landmarks_3d must be wrist-relative (landmark 0 at the origin); "
                f"got wrist at {l3[WRIST]}: subtract it in the detector"
            )
        object.__setattr__(self, "landmarks_3d", l3)
        if self.handedness not in ("left", "right"):
            raise ValueError(f"handedness must be 'left' or 'right', got {self.handedness!r}")
        w, h = self.image_size
        if w <= 0 or h <= 0:
            raise ValueError(f"image_size must be positive (width, height), got {self.image_size}")
        object.__setattr__(self, "image_size", (int(w), int(h)))
        if not np.isfinite(self.t):
            raise ValueError(f"t must be finite, got {self.t}")


@dataclass(frozen=True)
class WristPose:
    """Wrist pose in the camera frame: position [m] (3,), rotation (3, 3) camera_R_hand."""

    position: NDArray
    rotation: NDArray
    valid: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _as_finite("position", self.position, (3,)))
        object.__setattr__(self, "rotation", _as_finite("rotation", self.rotation, (3, 3)))

    @classmethod
    def _from_checked(cls, position: NDArray, rotation: NDArray, valid: bool) -> WristPose:
        """For a producer that has just built (3,) and (3, 3) float64 arrays of finite values
        and hands over ownership: the same frozen, read-only result without re-checking (the
        per-frame wrist stage, where the checks cost ~10 % of the solve)."""
        position.flags.writeable = False
        rotation.flags.writeable = False
        pose = object.__new__(cls)
        object.__setattr__(pose, "position", position)
        object.__setattr__(pose, "rotation", rotation)
        object.__setattr__(pose, "valid", valid)
        return pose


@dataclass(frozen=True)
class TeleopCommand:
    """What the env receives, in the robot base frame.

    `hand` holds the robot hand's actuator targets, in the order of the env's action layout
    (`oat_envs.action`; the env packs the command into its action). When `engaged` is False
    the robot holds where it is (the clutch is open).
    """

    wrist_position: NDArray
    wrist_rotation: NDArray
    hand: NDArray
    engaged: bool

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "wrist_position", _as_finite("wrist_position", self.wrist_position, (3,))
        )
        object.__setattr__(
            self, "wrist_rotation", _as_finite("wrist_rotation", self.wrist_rotation, (3, 3))
        )
        hand = np.asarray(self.hand, dtype=np.float64)
        object.__setattr__(self, "hand", _as_finite("hand", hand, hand.shape))


DEFAULT_FOCAL_GUESS_PX = 300.0
"""The paper's 'no calibration' guess (Table II: a 300 'mm' focal, i.e. 300 px here)."""


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics [px]. `width`/`height` are the image size the values refer to."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(np.isfinite(v) for v in vals):
            raise ValueError(f"intrinsics must be finite, got {vals}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")

    @classmethod
    def default_guess(
        cls, width: int, height: int, focal_px: float = DEFAULT_FOCAL_GUESS_PX
    ) -> CameraIntrinsics:
        """The paper's uncalibrated guess: principal point at the image centre, a stated focal."""
        return cls(focal_px, focal_px, width / 2.0, height / 2.0, int(width), int(height))

    @property
    def K(self) -> NDArray:  # noqa: N802 - the usual name
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, factor: float) -> CameraIntrinsics:
        """The same camera with both focal lengths multiplied by `factor`."""
        return CameraIntrinsics(
            self.fx * factor, self.fy * factor, self.cx, self.cy, self.width, self.height
        )

    def project(self, points: NDArray) -> NDArray:
        """(N, 3) camera-frame points [m] -> (N, 2) pixels."""
        p = np.asarray(points, dtype=np.float64)
        z = p[..., 2]
        return np.stack([self.fx * p[..., 0] / z + self.cx, self.fy * p[..., 1] / z + self.cy], -1)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("fx", "fy", "cx", "cy", "width", "height")}

    @classmethod
    def from_dict(cls, d: dict) -> CameraIntrinsics:
        return cls(
            float(d["fx"]),
            float(d["fy"]),
            float(d["cx"]),
            float(d["cy"]),
            int(d["width"]),
            int(d["height"]),
        )
