"""The synthetic operator: a simulated human in front of a virtual camera.

Each control step the caller (the collect loop, which knows the task's scripted expert) hands
the operator the robot wrist pose and grasp closure it *intends*, plus the robot wrist pose it
*sees*. The operator turns the intent into a human wrist pose in the camera frame (the inverse
of the camera→robot mapping, anchored where the clutch engaged), corrects slowly for what it
sees the robot do (a person closes the loop by eye), articulates a kinematic hand model
(`oat_teleop.hand_model`) for the closure, projects it through the camera intrinsics and adds
the errors a real detector makes. Its only output is the `HandFrame` a camera + MediaPipe
would give: ground truth never travels around the pipeline (it is kept in `truth` for
measuring errors only).

Error model (defaults, calibrated to MediaPipe on 583 real photos with ground truth, issue 13;
per landmark unless stated):
- 2D pixel error: a slowly varying bias (AR(1), time constant `bias_tau_s`, std
  `pixel_bias_px`) plus white jitter (`pixel_jitter_px`), both x1.5 at the wrist and thumb base
  (landmarks 0, 1, 2), where MediaPipe is worst. The stds are stated for a hand 256 px across
  and scale with the hand's size in the image (MediaPipe works on a resized hand crop).
  Defaults give a median 2D error of ~6 px on a 256-px hand (MediaPipe: 5.8 px).
- 3D hand error, all AR(1) with time constant `hand_tau_s` (2 s: an assumption, MediaPipe's
  3D errors follow the hand's pose, which changes over seconds) unless stated, applied to the
  true hand in its own frame before it is put back in the camera frame:
  - articulation: each finger bone's direction rotated by a random rotation vector of
    `bone_error_rad` std per axis, plus `shape_noise_m` per landmark and a per-episode
    per-landmark bias `shape_bias_m`: together ~15 mm rms after removing scale and rotation
    (MediaPipe: 15 mm);
  - global rotation: a random rotation vector of `rotation_error_deg` std per axis: median
    ~13 deg, p90 ~23 deg (MediaPipe: 13 / 24 deg);
  - size: a per-episode factor `scale_mean` +- `scale_error` (MediaPipe's size / the true
    size: median 1.04, p10 0.94, p90 1.11): its metric hand is an average hand;
  - tilt: a palm whose normal is more than `tilt_onset_deg` off the optical axis is reported
    flattened towards the image plane by `tilt_rotation_per_deg` and shrunk by
    `tilt_shrink_per_deg` per degree beyond it (MediaPipe, palms tilted 55-63 deg: 6-24 % too
    small, 20-52 deg rotated).
  `ErrorModel.mild()` is the earlier, kinder model (5 mm shape bias, 5 % scale, no rotation).
- Dropped frames: each frame lost with probability `drop_prob`, in bursts (a lost frame is
  followed by another with probability `drop_burst`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from oat_teleop.hand_model import (
    BONE_CHILD,
    BONE_PARENT,
    HUMAN_GRASPS,
    HandModel,
    PinchShape,
    human_grasp,
)
from oat_teleop.types import CameraIntrinsics, Handedness, HandFrame, WristPose

# Camera placement of the paper's recommendation: on the desk below the hand, looking up.
# Columns of base_R_camera are the camera axes in the base frame: x (image right) = base -y,
# y (image down) = base +x, z (forward) = base +z (up). camera_R_base is its transpose.
CAMERA_BELOW_R_BASE = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).T


@dataclass(frozen=True)
class ErrorModel:
    """What a real detector gets wrong; see the module docstring. `perfect()` = none."""

    pixel_bias_px: float = 4.5
    pixel_jitter_px: float = 1.5
    bias_tau_s: float = 0.5
    hand_tau_s: float = 2.0
    shape_bias_m: float = 0.005
    shape_noise_m: float = 0.002
    bone_error_rad: float = 0.27
    rotation_error_deg: float = 7.8
    scale_mean: float = 1.03
    scale_error: float = 0.055
    tilt_onset_deg: float = 50.0
    tilt_rotation_per_deg: float = 4.0
    tilt_shrink_per_deg: float = 0.02
    drop_prob: float = 0.02
    drop_burst: float = 0.5

    @classmethod
    def perfect(cls) -> ErrorModel:
        return cls(
            pixel_bias_px=0.0,
            pixel_jitter_px=0.0,
            shape_bias_m=0.0,
            shape_noise_m=0.0,
            bone_error_rad=0.0,
            rotation_error_deg=0.0,
            scale_mean=1.0,
            scale_error=0.0,
            tilt_rotation_per_deg=0.0,
            tilt_shrink_per_deg=0.0,
            drop_prob=0.0,
            drop_burst=0.0,
        )

    @classmethod
    def mild(cls) -> ErrorModel:
        """About the model before issue 13: a 5 mm palm shape bias, 5 % scale, no articulation,
        rotation or tilt error."""
        return cls(
            shape_bias_m=0.005,
            shape_noise_m=0.0015,
            bone_error_rad=0.0,
            rotation_error_deg=0.0,
            scale_mean=1.0,
            scale_error=0.05,
            tilt_rotation_per_deg=0.0,
            tilt_shrink_per_deg=0.0,
        )

    def to_dict(self) -> dict:
        return asdict(self)


class DetectorErrors:
    """The error model's state (the AR(1) biases); `apply` turns true camera-frame keypoints
    into the (landmarks_2d, landmarks_3d) a detector would report.

    `dt=None` draws every error afresh (independent images); otherwise the slowly varying
    terms follow their AR(1) processes over `dt` [s]."""

    def __init__(self, errors: ErrorModel, rng: np.random.Generator) -> None:
        self.errors = errors
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        e = self.errors
        self.rng = rng
        # the main stream draws what the mild (pre-issue-13) model drew, in its order, so that
        # `ErrorModel.mild()` replays its episodes; the articulation and rotation errors come
        # from a child stream
        self._bias2d = rng.normal(0.0, e.pixel_bias_px, (21, 2))
        self._noise3d = rng.normal(0.0, e.shape_noise_m, (21, 3))
        self._palm_bias = rng.normal(0.0, e.shape_bias_m, (21, 3))  # hand frame, per episode
        self._palm_bias[0] = 0.0
        self.scale = e.scale_mean + float(rng.normal(0.0, e.scale_error))
        self._hand_rng = np.random.default_rng(rng.bit_generator.seed_seq.spawn(1)[0])
        self._bone = self._hand_rng.normal(0.0, e.bone_error_rad, (15, 3))
        self._rot = self._hand_rng.normal(0.0, np.deg2rad(e.rotation_error_deg), 3)
        self._jitter = np.zeros((21, 2))

    def advance(self, dt: float | None) -> None:
        """One frame of the slowly varying terms (every frame, detected or dropped)."""
        e, rng = self.errors, self.rng
        a, s = _ar1(dt, e.bias_tau_s)
        self._bias2d = a * self._bias2d + s * rng.normal(0.0, e.pixel_bias_px, (21, 2))
        self._noise3d = a * self._noise3d + s * rng.normal(0.0, e.shape_noise_m, (21, 3))
        self._jitter = rng.normal(0.0, e.pixel_jitter_px, (21, 2))
        a, s = _ar1(dt, e.hand_tau_s)
        hr = self._hand_rng
        self._bone = a * self._bone + s * hr.normal(0.0, e.bone_error_rad, (15, 3))
        rot_std = np.deg2rad(e.rotation_error_deg)
        self._rot = a * self._rot + s * hr.normal(0.0, rot_std, 3)
        if dt is None:
            self.scale = e.scale_mean + float(rng.normal(0.0, e.scale_error))

    def apply(
        self,
        keypoints_cam: NDArray,
        rotation: NDArray,
        intrinsics: CameraIntrinsics,
        dt: float | None = None,
        advanced: bool = False,
    ) -> tuple[NDArray, NDArray]:
        """(21, 3) true keypoints [m] in the camera frame and the true camera_R_hand (3, 3) ->
        the detector's (21, 2) pixels and (21, 3) wrist-relative metres."""
        if not advanced:
            self.advance(dt)
        e = self.errors
        kp = np.asarray(keypoints_cam, dtype=np.float64)
        px = intrinsics.project(kp)
        weight = np.ones((21, 1))
        weight[list(_WEAK_LANDMARKS)] = 1.5
        weight *= np.ptp(px, axis=0).max() / 256.0  # the error model is stated for a 256-px hand
        l2 = px + weight * (self._bias2d + self._jitter)
        # the 3D hand, in the true hand frame: bones re-articulated, palm mis-shaped
        local = (kp - kp[0]) @ rotation
        bones = local[list(BONE_CHILD)] - local[list(BONE_PARENT)]
        bones = np.einsum("mab,mb->ma", _rotations(self._bone), bones)
        out = local.copy()
        for m, (i, j) in enumerate(zip(BONE_PARENT, BONE_CHILD, strict=True)):
            out[j] = out[i] + bones[m]  # parents come first in the bone order
        out += self._palm_bias  # per-landmark shape bias (the mild model's only shape error)
        # tilt: flatten a palm tilted beyond the onset towards the image plane, and shrink it
        normal = rotation[:, 2]
        tilt = float(np.degrees(np.arccos(min(1.0, abs(normal[2])))))
        over = max(0.0, tilt - e.tilt_onset_deg)
        r_err = _rotations(self._rot[None])[0]
        if over > 0.0:
            # about the axis that turns the normal towards the optical axis (+-z)
            target = np.array([0.0, 0.0, np.sign(normal[2]) or 1.0])
            axis = np.cross(normal, target)
            axis /= max(np.linalg.norm(axis), 1e-12)
            angle = min(np.deg2rad(e.tilt_rotation_per_deg * over), np.deg2rad(tilt))
            r_err = _rotations((axis * angle)[None])[0] @ r_err
        size = self.scale * max(0.5, 1.0 - e.tilt_shrink_per_deg * over)
        l3 = (out * size) @ rotation.T @ r_err.T + self._noise3d
        return l2, l3 - l3[0]


def _ar1(dt: float | None, tau: float) -> tuple[float, float]:
    """(decay, innovation std factor) of a unit-variance AR(1) process over dt [s]; dt=None
    draws afresh."""
    if dt is None:
        return 0.0, 1.0
    a = float(np.exp(-dt / max(tau, 1e-6)))
    return a, float(np.sqrt(1.0 - a * a))


def _rotations(w: NDArray) -> NDArray:
    """(K, 3, 3) rotation matrices of the rotation vectors w (K, 3)."""
    return np.stack([SO3.exp(v).as_matrix() for v in np.asarray(w, dtype=np.float64)])


_WEAK_LANDMARKS = (0, 1, 2)  # wrist and thumb base: MediaPipe's worst


class SyntheticOperator:
    """A simulated human hand in front of a virtual camera; an iterator of `HandFrame | None`.

    Use: `reset()`, then each step `command(...)` followed by `next(operator)`.

    Args:
        intrinsics: the virtual camera.
        camera_R_base: (3, 3) rotation taking robot-base vectors into the camera frame — the same
            camera placement the pipeline's camera→robot mapping is configured with (a person
            knows how the robot responds to their hand).
        position_scale: robot metres per human metre (the mapping's scale).
        handedness: the operator's hand.
        errors: the detector error model.
        home_depth: distance of the hand from the camera at the clutch anchor [m].
        feedback_gain: [1/s] how fast the operator corrects a robot that ends up off target.
        max_correction: [m, robot frame] the most the operator shifts their hand away from the
            intended motion to correct the robot (bounded, so that a robot held back by a
            contact or the IK's reach does not wind the hand off indefinitely). 0.05, 0.10 and
            0.15 m gave the same success over 40 seeds of pick-place + stack (77, 76, 76 of 80).
        max_rotation_correction: [rad] the most the operator turns their hand away from the
            intended rotation to correct the gripper's orientation.
        still_speed: [m/s] the intended motion counts as at rest below this speed.
        home_offset: (3,) [m, camera frame] where the relaxed hand sits relative to the image
            centre at `home_depth` (two hands: one to each side).
        seed: the random stream of the error model.
        grasp: the human grasp the operator closes its hand in (`hand_model.HUMAN_GRASPS`):
            "power" (`grasp_pose`, from a flat open hand) or "pinch" (`pinch_pose`, thumb to
            index + middle from a pre-shaped hand, the way a person picks a small object with
            a dexterous robot hand).
        pinch: the shape of that pinch (`hand_model.PinchShape`, default its defaults): how this
            person shapes their pinch for the robot hand they operate.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        camera_R_base: NDArray,  # noqa: N803
        position_scale: float = 1.0,
        handedness: Handedness = "right",
        errors: ErrorModel | None = None,
        home_depth: float = 0.65,
        feedback_gain: float = 2.0,
        max_correction: float = 0.05,
        max_rotation_correction: float = 0.5,
        still_speed: float = 0.03,
        fps: float = 30.0,
        seed: int = 0,
        home_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
        grasp: str = "power",
        pinch: PinchShape | None = None,
    ) -> None:
        if grasp not in HUMAN_GRASPS:
            raise ValueError(f"unknown human grasp {grasp!r}; valid: {list(HUMAN_GRASPS)}")
        self.grasp = grasp
        self.pinch = pinch
        r = np.asarray(camera_R_base, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
            raise ValueError("camera_R_base must be a (3, 3) rotation matrix")
        if position_scale <= 0:
            raise ValueError(f"position_scale must be positive, got {position_scale}")
        self.intrinsics = intrinsics
        self.camera_R_base = r
        self.position_scale = float(position_scale)
        self.handedness: Handedness = handedness
        self.errors = errors or ErrorModel()
        self.home_depth = home_depth
        self.feedback_gain = feedback_gain
        self.max_correction = max_correction
        self.max_rotation_correction = max_rotation_correction
        self.still_speed = still_speed
        self.dt = 1.0 / fps
        self.hand = HandModel(handedness)
        self.image_size = (intrinsics.width, intrinsics.height)
        self.last_image = None  # a virtual camera has no pixels (the live view draws a canvas)
        self.seed = seed
        self.home_offset = np.asarray(home_offset, dtype=np.float64).reshape(3)
        self.reset(seed)

    # ---------------------------------------------------------------- protocol
    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(self.seed if seed is None else seed)
        self._errors = DetectorErrors(self.errors, self.rng)
        self._dropping = False
        self._anchor: tuple[NDArray, NDArray, NDArray, NDArray] | None = None
        self._correction = np.zeros(3)
        self._rot_correction = np.zeros(3)
        self._intent: tuple[NDArray, NDArray, float] | None = None
        self.t = 0.0
        self.truth: WristPose | None = None
        self.closure = 0.0

    def home_pose(self) -> tuple[NDArray, NDArray]:
        """The operator's relaxed hand pose in the camera frame: palm towards the camera."""
        # Hand z (out of the palm) faces the camera (-z_cam); fingers (hand x) point away from the
        # operator, i.e. along base +x mapped into the camera.
        x = self.camera_R_base @ np.array([1.0, 0.0, 0.0])
        z = np.array([0.0, 0.0, -1.0])
        x = x - (x @ z) * z
        x /= np.linalg.norm(x)
        rot = np.stack([x, np.cross(z, x), z], axis=1)
        # The wrist sits ~9 cm behind the image centre so that the whole hand is in view.
        pos = np.array([0.0, 0.0, self.home_depth]) - 0.09 * x + self.home_offset
        return pos, rot

    def engage(self, robot_pos: NDArray, robot_rot: NDArray) -> None:
        """The clutch engaged: remember where the hand and the robot were."""
        hp, hr = self.truth_or_home()
        self._anchor = (hp, hr, np.array(robot_pos, float), np.array(robot_rot, float))
        self._correction = np.zeros(3)
        self._rot_correction = np.zeros(3)

    @property
    def engaged(self) -> bool:
        return self._anchor is not None

    def truth_or_home(self) -> tuple[NDArray, NDArray]:
        if self.truth is not None:
            return self.truth.position, self.truth.rotation
        return self.home_pose()

    def command(
        self,
        target_pos: NDArray,
        target_rot: NDArray,
        closure: float,
        robot_pos: NDArray | None = None,
        robot_rot: NDArray | None = None,
    ) -> None:
        """What the operator wants the robot to do now, and (optionally) where it sees it.

        A person corrects a robot that came to rest off target, not one still on its way: the
        correction integrates the error only while the intended position is (nearly) still.
        Given `robot_rot`, the gripper's orientation is corrected the same way (bounded by
        `max_rotation_correction`): a detector's drifting 3D rotation error turns the robot,
        and a person turns their hand back by eye.
        """
        target = np.asarray(target_pos, float)
        if self._anchor is not None and robot_pos is not None:
            still = (
                self._intent is not None
                and np.linalg.norm(target - self._intent[0]) / self.dt < self.still_speed
            )
            if still:
                err = target - np.asarray(robot_pos, float)
                self._correction += self.feedback_gain * self.dt * err
                n = np.linalg.norm(self._correction)
                if n > self.max_correction:
                    self._correction *= self.max_correction / n
                if robot_rot is not None:
                    rerr = SO3.from_matrix(
                        np.asarray(target_rot, float) @ np.asarray(robot_rot, float).T
                    ).log()
                    self._rot_correction += self.feedback_gain * self.dt * rerr
                    n = np.linalg.norm(self._rot_correction)
                    if n > self.max_rotation_correction:
                        self._rot_correction *= self.max_rotation_correction / n
        self._intent = (target, np.asarray(target_rot, float), closure)

    def __iter__(self) -> SyntheticOperator:
        return self

    def __next__(self) -> HandFrame | None:
        self.t += self.dt
        pos, rot = self._human_wrist()
        self.closure = 0.0 if self._intent is None else float(np.clip(self._intent[2], 0, 1))
        self.truth = WristPose(pos, rot)
        kp = self.hand.keypoints(human_grasp(self.grasp, self.closure, self.pinch), rot, pos)
        frame = self._detect(kp)
        return frame

    # ---------------------------------------------------------------- internals
    def _human_wrist(self) -> tuple[NDArray, NDArray]:
        if self._anchor is None or self._intent is None:
            return self.truth_or_home()
        hp0, hr0, rp0, rr0 = self._anchor
        tp, tr, _ = self._intent
        r_cb = self.camera_R_base
        dp_robot = tp + self._correction - rp0
        pos = hp0 + r_cb @ dp_robot / self.position_scale
        # Relative rotation in the base frame, seen in the camera frame, applied to the hand.
        d_rot = SO3.exp(self._rot_correction).as_matrix() @ tr @ rr0.T
        rot = r_cb @ d_rot @ r_cb.T @ hr0
        return pos, SO3.from_matrix(rot).as_matrix()

    def _detect(self, keypoints_cam: NDArray) -> HandFrame | None:
        e = self.errors
        self._errors.advance(self.dt)
        drop = self.rng.random() < (e.drop_burst if self._dropping else e.drop_prob)
        self._dropping = bool(drop)
        if drop or np.any(keypoints_cam[:, 2] < 0.05):
            return None
        rot = self.truth.rotation if self.truth is not None else np.eye(3)
        l2, l3 = self._errors.apply(keypoints_cam, rot, self.intrinsics, self.dt, advanced=True)
        w, h = self.image_size
        if np.any(l2 < 0) or np.any(l2[:, 0] >= w) or np.any(l2[:, 1] >= h):
            return None  # the hand left the image: the detector sees nothing
        return HandFrame(self.t, l2, l3, self.handedness, 0.95, (w, h))

    def close(self) -> None:
        """Nothing to release; present for the source protocol."""

    def settings(self) -> dict:
        return {
            "intrinsics": self.intrinsics.to_dict(),
            "camera_R_base": self.camera_R_base.tolist(),
            "position_scale": self.position_scale,
            "handedness": self.handedness,
            "errors": self.errors.to_dict(),
            "home_depth": self.home_depth,
            "feedback_gain": self.feedback_gain,
            "grasp": self.grasp,
            "pinch": None if self.pinch is None else asdict(self.pinch),
        }
