"""A kinematic human hand: 21 MediaPipe keypoints from a few anatomical parameters.

It is the ground truth for tests and benchmarks and the body of the synthetic operator.

Hand frame (the same frame `wrist.palm_rotation` estimates, so a model rendered with
`wrist_rotation=R` has palm frame exactly `R`):
    origin  the wrist (landmark 0);
    +x      from the wrist towards the middle-finger MCP (landmark 9);
    +z      the palm normal, pointing OUT OF THE PALM (the palmar / grasping side; fingers
            flex towards +z);
    +y      z cross x: towards the little finger for a right hand, towards the thumb for a
            left hand (a left hand is the right hand mirrored in y).

Bone lengths are adult averages (hand length wrist-to-middle-tip about 0.185 m at scale 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from oat_teleop.types import FINGERS, CameraIntrinsics, Handedness, HandFrame

FINGER_NAMES = ("thumb", "index", "middle", "ring", "pinky")
# The 15 finger bones: bone m goes from landmark BONE_PARENT[m] to landmark BONE_CHILD[m].
BONE_PARENT = tuple(j for f in FINGER_NAMES for j in FINGERS[f][:-1])
BONE_CHILD = tuple(j for f in FINGER_NAMES for j in FINGERS[f][1:])

# Right hand, hand frame [m]: base joint of each finger chain (thumb: CMC = landmark 1,
# others: MCP = landmarks 5, 9, 13, 17). All MCPs lie in the z = 0 palm plane and the middle
# MCP on +x, so the palm-plane fit reproduces the model frame exactly.
_BASE = {
    "thumb": (0.028, -0.022, 0.0),
    "index": (0.086, -0.024, 0.0),
    "middle": (0.090, 0.0, 0.0),
    "ring": (0.084, 0.020, 0.0),
    "pinky": (0.076, 0.038, 0.0),
}
# Lengths of the three bones after the base joint [m] (thumb: metacarpal, proximal, distal).
_BONES = {
    "thumb": (0.040, 0.032, 0.028),
    "index": (0.042, 0.025, 0.021),
    "middle": (0.046, 0.028, 0.023),
    "ring": (0.043, 0.027, 0.022),
    "pinky": (0.034, 0.020, 0.019),
}
# Rest direction of each finger in the palm plane, angle from +x towards +y [rad].
_SPLAY = {"thumb": np.deg2rad(-50.0), "index": -0.12, "middle": 0.0, "ring": 0.10, "pinky": 0.22}
# Opposition swings the thumb about the hand x axis towards the palmar side by up to this.
_MAX_OPPOSITION = np.deg2rad(75.0)


@dataclass(frozen=True)
class HandPose:
    """Articulation of one hand.

    Attributes:
        flexion: (5, 3) [rad] per finger (thumb, index, middle, ring, pinky) the flexion of its
            three joints (MCP, PIP, DIP; thumb: CMC, MCP, IP); positive bends towards the palm.
        abduction: (5,) [rad] sideways spread at the base joint, positive towards +y of a right
            hand (away from the thumb).
        thumb_opposition: in [0, 1], 0 = thumb in the palm plane, 1 = fully opposed.
        scale: overall hand size factor (1 = average adult).
    """

    flexion: NDArray = field(default_factory=lambda: np.zeros((5, 3)))
    abduction: NDArray = field(default_factory=lambda: np.zeros(5))
    thumb_opposition: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        flex = np.asarray(self.flexion, dtype=np.float64)
        abd = np.asarray(self.abduction, dtype=np.float64)
        if flex.shape != (5, 3):
            raise ValueError(f"flexion must have shape (5, 3) [finger, joint], got {flex.shape}")
        if abd.shape != (5,):
            raise ValueError(f"abduction must have shape (5,), got {abd.shape}")
        if not (np.all(np.isfinite(flex)) and np.all(np.isfinite(abd))):
            raise ValueError("flexion and abduction must be finite")
        if not 0.0 <= self.thumb_opposition <= 1.0:
            raise ValueError(f"thumb_opposition must be in [0, 1], got {self.thumb_opposition}")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale must be positive, got {self.scale}")
        object.__setattr__(self, "flexion", flex.copy())
        object.__setattr__(self, "abduction", abd.copy())


def grasp_pose(
    closure: float, scale: float = 1.0, spread: float = 0.0, thumb_spread: float = 0.0
) -> HandPose:
    """A natural hand for a scalar grasp closure in [0, 1] (0 = open flat hand, 1 = a closed
    grasp, thumb tip about 2 cm from the index tip; the thumb-index distance falls from
    about 10 cm nearly monotonically). `spread` [rad] fans the
    fingers (abduction) in the open hand; `thumb_spread` [rad] moves the thumb away from the
    index in the open hand (both fade out as the hand closes)."""
    c = float(closure)
    if not (np.isfinite(c) and -1e-9 <= c <= 1.0 + 1e-9):
        raise ValueError(f"closure must be in [0, 1], got {closure}")
    c = min(max(c, 0.0), 1.0)
    finger = np.array([0.8, 0.9, 0.5]) * c  # MCP, PIP, DIP at a full grasp [rad]
    flex = np.tile(finger, (5, 1))
    flex[0] = np.array([0.15, 0.3, 0.35]) * c
    abd = np.array([0.0, -1.0, 0.0, 1.0, 2.0]) * spread * (1.0 - c)
    abd[0] -= thumb_spread * (1.0 - c)
    return HandPose(flex, abd, thumb_opposition=0.3 + 0.7 * c, scale=scale)


#: the human grasps the synthetic operator can make (`SyntheticOperator(grasp=...)`)
HUMAN_GRASPS = ("power", "pinch", "wide")
#: [rad] thumb abduction (away from the index) of the "wide" grasp's open hand: a thumb-index
#: spread of ~13.4 cm instead of the flat hand's ~10.4 cm
WIDE_THUMB_ABDUCTION = 0.3


@dataclass(frozen=True)
class PinchShape:
    """A human precision pinch between an open (closure 0) and a closed (1) pose, each joint
    angle linear in the closure [rad]: `finger_open/close` the (MCP, PIP, DIP) flexion of the
    index and middle finger, `thumb_open/close` the thumb's (CMC, MCP, IP), `opposition_open/
    close` its opposition; ring and little finger stay curled (`curl`)."""

    finger_open: tuple[float, float, float] = (0.3, 0.3, 0.2)
    finger_close: tuple[float, float, float] = (0.75, 0.8, 0.45)
    thumb_open: tuple[float, float, float] = (0.0, 0.0, 0.0)
    thumb_close: tuple[float, float, float] = (0.15, 0.3, 0.3)
    opposition_open: float = 0.2
    opposition_close: float = 0.6
    curl: tuple[float, float, float] = (1.3, 1.5, 0.9)

    def __post_init__(self) -> None:
        for k in ("opposition_open", "opposition_close"):
            if not 0.0 <= getattr(self, k) <= 1.0:
                raise ValueError(f"PinchShape.{k} must be in [0, 1], got {getattr(self, k)}")


def pinch_pose(closure: float, scale: float = 1.0, shape: PinchShape | None = None) -> HandPose:
    """A precision pinch for a scalar closure in [0, 1]: thumb against the index and middle
    fingertips, ring and little finger curled into the palm, out of the way. 0 = the pre-shaped
    hand a person brings to a small object (fingers half bent, thumb opened: about 10 cm from
    thumb tip to index tip with the default `PinchShape`), 1 = the pinch closed (about 2 cm).
    What a person does to pick a small object with a dexterous robot hand; `grasp_pose`'s
    flat open hand sweeps such an object away when it closes."""
    c = float(closure)
    if not (np.isfinite(c) and -1e-9 <= c <= 1.0 + 1e-9):
        raise ValueError(f"closure must be in [0, 1], got {closure}")
    c = min(max(c, 0.0), 1.0)
    p = shape or PinchShape()

    def lerp(a: tuple | float, b: tuple | float) -> NDArray:
        return np.asarray(a, float) + c * (np.asarray(b, float) - np.asarray(a, float))

    flex = np.empty((5, 3))
    flex[1:3] = lerp(p.finger_open, p.finger_close)  # index, middle
    flex[3:5] = np.asarray(p.curl, float)  # ring, little: curled away
    flex[0] = lerp(p.thumb_open, p.thumb_close)
    opposition = float(np.clip(lerp(p.opposition_open, p.opposition_close), 0.0, 1.0))
    return HandPose(flex, np.zeros(5), thumb_opposition=opposition, scale=scale)


def human_grasp(name: str, closure: float, pinch: PinchShape | None = None) -> HandPose:
    """The `HUMAN_GRASPS` pose `name` at `closure`: "power" (`grasp_pose`), "pinch"
    (`pinch_pose` of shape `pinch`) or "wide" (the power grasp from a wide-open hand)."""
    if name == "power":
        return grasp_pose(closure)
    if name == "pinch":
        return pinch_pose(closure, shape=pinch)
    if name == "wide":
        # the power grasp from a hand opened wide, thumb spread away from the index: what a
        # person does to open a parallel gripper fully (its jaws follow the thumb-index spread)
        return grasp_pose(closure, thumb_spread=WIDE_THUMB_ABDUCTION)
    raise ValueError(f"unknown human grasp {name!r}; valid: {list(HUMAN_GRASPS)}")


def _finger_chain(name: str, flex: NDArray, abd: float, opposition: float) -> NDArray:
    """(4, 3) base joint + three bone ends of one right-hand finger, hand frame, scale 1."""
    base = np.array(_BASE[name])
    ang = _SPLAY[name] + abd
    d0 = np.array([np.cos(ang), np.sin(ang), 0.0])  # rest bone direction
    if name == "thumb":
        # Flexion curls the thumb across the palm (+y) and towards the palmar side (+z);
        # opposition swings the whole chain about x towards +z.
        bend = np.array([0.0, 0.6, 0.8])
        bend -= (bend @ d0) * d0
        bend /= np.linalg.norm(bend)
        a = -_MAX_OPPOSITION * opposition
        ca, sa = np.cos(a), np.sin(a)
        rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        d0, bend = rx @ d0, rx @ bend
    else:
        bend = np.array([0.0, 0.0, 1.0])
    out = np.empty((4, 3))
    out[0] = base
    theta = 0.0
    for k, length in enumerate(_BONES[name]):
        theta += flex[k]
        out[k + 1] = out[k] + length * (np.cos(theta) * d0 + np.sin(theta) * bend)
    return out


class HandModel:
    """Synthetic hand: `keypoints(pose, wrist_rotation, wrist_position) -> (21, 3)`.

    Args:
        handedness: "right" or "left" (the left hand is the right one mirrored in hand-frame y).
    """

    def __init__(self, handedness: Handedness = "right") -> None:
        if handedness not in ("left", "right"):
            raise ValueError(f"handedness must be 'left' or 'right', got {handedness!r}")
        self.handedness: Handedness = handedness

    def reset(self) -> None:
        """Stateless; present for the stage protocol."""

    def local_keypoints(self, pose: HandPose) -> NDArray:
        """(21, 3) [m] keypoints in the hand frame (wrist at the origin)."""
        kp = np.zeros((21, 3))
        for f, name in enumerate(FINGER_NAMES):
            kp[list(FINGERS[name])] = _finger_chain(
                name, pose.flexion[f], float(pose.abduction[f]), pose.thumb_opposition
            )
        kp *= pose.scale
        if self.handedness == "left":
            kp[:, 1] *= -1.0
        return kp

    def keypoints(
        self,
        pose: HandPose,
        wrist_rotation: NDArray | None = None,
        wrist_position: NDArray | None = None,
    ) -> NDArray:
        """(21, 3) [m] keypoints in a frame F, given F_R_hand (3, 3) and the wrist in F (3,)."""
        r = np.eye(3) if wrist_rotation is None else np.asarray(wrist_rotation, dtype=np.float64)
        t = np.zeros(3) if wrist_position is None else np.asarray(wrist_position, dtype=np.float64)
        if r.shape != (3, 3) or t.shape != (3,):
            raise ValueError(
                f"wrist_rotation must be (3, 3) and wrist_position (3,), got {r.shape}, {t.shape}"
            )
        return self.local_keypoints(pose) @ r.T + t


def hand_frame_from_keypoints(
    keypoints_camera: NDArray,
    intrinsics: CameraIntrinsics,
    handedness: Handedness,
    t: float = 0.0,
    score: float = 1.0,
) -> HandFrame:
    """The HandFrame a perfect detector would report for (21, 3) camera-frame keypoints [m]:
    landmarks_2d = their projection [px], landmarks_3d = keypoints minus the wrist."""
    kp = np.asarray(keypoints_camera, dtype=np.float64)
    if kp.shape != (21, 3):
        raise ValueError(f"keypoints_camera must have shape (21, 3), got {kp.shape}")
    if np.any(kp[:, 2] <= 1e-6):
        raise ValueError("every keypoint must be in front of the camera (z > 0) to be projected")
    return HandFrame(
        t=float(t),
        landmarks_2d=intrinsics.project(kp),
        landmarks_3d=kp - kp[0],
        handedness=handedness,
        score=float(score),
        image_size=(intrinsics.width, intrinsics.height),
    )
