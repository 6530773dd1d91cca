"""Camera -> robot mapping with a clutch.

Engaging captures the human wrist pose (camera frame) and the robot end-effector pose (robot base
frame). Afterwards the robot target moves by the human's motion since then, rotated into the base
frame by `base_R_camera` and scaled:

    p_robot = p_robot0 + s_p * base_R_camera (p_human - p_human0)
    R_robot = exp(s_r * log(dR)) R_robot0,   dR = base_R_camera (R_human R_human0^T) base_R_camera^T

(the human's rotation increment, expressed in the base frame, applied on the left). Disengaged, the
mapping has no target: the caller holds the robot.

Camera placements (robot base frame: z up, x forward = away from the operator, y left):
- "below": on the table under the hand, looking up, image top pointing forward (the paper's
  recommendation: best landmark accuracy, no self-occlusion while grasping).
- "front": a laptop webcam in front of the operator looking back at them (camera z = -x),
  image right = the operator's left (+y), image down = -z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from oat_teleop.types import WristPose

Placement = Literal["below", "front"]

#: base_R_camera for the named camera placements (columns: camera x, y, z in the base frame)
PLACEMENTS: dict[str, tuple[tuple[float, ...], ...]] = {
    "below": ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "front": ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
}


def base_R_camera_for(placement: str) -> NDArray:  # noqa: N802 - frame names
    """(3, 3) base_R_camera of a named placement (see the module docstring)."""
    if placement not in PLACEMENTS:
        raise ValueError(f"unknown camera placement {placement!r}; choose from {list(PLACEMENTS)}")
    return np.array(PLACEMENTS[placement])


@dataclass(frozen=True)
class MappingConfig:
    """base_R_camera (3, 3); position_scale (robot m per human m); rotation_scale (1 follows the
    hand's rotation, 0 keeps the robot's orientation at engagement)."""

    base_R_camera: tuple[tuple[float, ...], ...] = PLACEMENTS["front"]
    position_scale: float = 1.0
    rotation_scale: float = 1.0
    placement: str = "front"

    def __post_init__(self) -> None:
        r = np.asarray(self.base_R_camera, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
            raise ValueError(f"base_R_camera must be a 3x3 rotation, got {r.tolist()}")
        if np.linalg.det(r) < 0:
            raise ValueError("base_R_camera must have det +1 (a rotation, not a reflection)")
        if not (self.position_scale > 0 and 0 <= self.rotation_scale <= 2):
            raise ValueError(
                f"need position_scale > 0 and rotation_scale in [0, 2]; got "
                f"{self.position_scale}, {self.rotation_scale}"
            )
        object.__setattr__(self, "base_R_camera", tuple(tuple(row) for row in r.tolist()))

    @classmethod
    def for_placement(cls, placement: Placement, **kwargs: float) -> MappingConfig:
        if placement not in PLACEMENTS:
            raise ValueError(
                f"unknown camera placement {placement!r}; choose from {list(PLACEMENTS)}"
            )
        return cls(base_R_camera=PLACEMENTS[placement], placement=placement, **kwargs)

    def to_dict(self) -> dict:
        return {
            "base_R_camera": [list(r) for r in self.base_R_camera],
            "position_scale": self.position_scale,
            "rotation_scale": self.rotation_scale,
            "placement": self.placement,
        }


class CameraToRobotMapping:
    """Relative, scaled camera -> robot-base mapping; `map(human) -> (position, rotation)`."""

    def __init__(self, config: MappingConfig | None = None) -> None:
        self.config = config or MappingConfig()
        self._b = np.asarray(self.config.base_R_camera)
        self.reset()

    def reset(self) -> None:
        self._anchor: tuple[NDArray, SO3, NDArray, SO3] | None = None

    @property
    def engaged(self) -> bool:
        return self._anchor is not None

    @property
    def robot_anchor(self) -> tuple[NDArray, NDArray] | None:
        """(position (3,), rotation (3, 3)) of the robot when the clutch engaged."""
        if self._anchor is None:
            return None
        return self._anchor[2].copy(), self._anchor[3].as_matrix()

    def engage(self, human: WristPose, robot_position: NDArray, robot_rotation: NDArray) -> None:
        """Capture the human wrist (camera frame) and robot ee pose (base frame)."""
        rp = np.asarray(robot_position, dtype=np.float64).reshape(3)
        rr = np.asarray(robot_rotation, dtype=np.float64)
        if rr.shape != (3, 3) or not (np.all(np.isfinite(rp)) and np.all(np.isfinite(rr))):
            raise ValueError("robot pose must be a finite (3,) position and (3, 3) rotation")
        self._anchor = (
            np.array(human.position, dtype=np.float64),
            SO3.from_matrix(human.rotation),
            rp,
            SO3.from_matrix(rr),
        )

    def disengage(self) -> None:
        self._anchor = None

    def map(self, human: WristPose) -> tuple[NDArray, NDArray]:
        """Robot target (position (3,), rotation (3, 3)) in the base frame for a human wrist."""
        if self._anchor is None:
            raise RuntimeError("the clutch is disengaged: engage() before mapping a pose")
        hp0, hr0, rp0, rr0 = self._anchor
        c = self.config
        b = self._b
        pos = rp0 + c.position_scale * (b @ (np.asarray(human.position) - hp0))
        d_cam = SO3.from_matrix(human.rotation) @ hr0.inverse()  # world-frame increment
        d_base = SO3.from_matrix(b @ d_cam.as_matrix() @ b.T)
        if c.rotation_scale != 1.0:
            d_base = SO3.exp(c.rotation_scale * d_base.log())
        return pos, (d_base @ rr0).as_matrix()

    def settings(self) -> dict:
        return self.config.to_dict()
