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

Error model (defaults, per landmark unless stated):
- 2D pixel error: a slowly varying bias (AR(1), time constant `bias_tau_s`, std
  `pixel_bias_px`) plus white jitter (`pixel_jitter_px`), both x1.5 at the wrist and thumb base
  (landmarks 0, 1, 2), where MediaPipe is worst. The stds are stated for a hand 256 px across
  and scale with the hand's size in the image (MediaPipe works on a resized hand crop).
  Defaults give a median 2D error of ~6 px on a 256-px hand, as measured for MediaPipe on real
  photos with ground truth.
- 3D shape error: a per-episode shape bias (`shape_bias_m` std per landmark, fixed in the hand
  frame: MediaPipe mis-shapes a given hand consistently), AR(1) noise of `shape_noise_m` on the
  wrist-relative 3D landmarks, and a per-episode hand-scale error (`scale_error` std,
  relative): MediaPipe's metric 3D hand is an average hand, so a real hand of another size is
  reported at the wrong scale — which is what makes depth ambiguous.
- Dropped frames: each frame lost with probability `drop_prob`, in bursts (a lost frame is
  followed by another with probability `drop_burst`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.types import CameraIntrinsics, Handedness, HandFrame, WristPose

# Camera placement of the paper's recommendation: on the desk below the hand, looking up.
# Columns of base_R_camera are the camera axes in the base frame: x (image right) = base -y,
# y (image down) = base +x, z (forward) = base +z (up). camera_R_base is its transpose.
CAMERA_BELOW_R_BASE = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).T


@dataclass(frozen=True)
class ErrorModel:
    """What a real detector gets wrong; see the module docstring. All zeros = a perfect one."""

    pixel_bias_px: float = 4.5
    pixel_jitter_px: float = 1.5
    bias_tau_s: float = 0.5
    shape_bias_m: float = 0.005
    shape_noise_m: float = 0.0015
    scale_error: float = 0.05
    drop_prob: float = 0.02
    drop_burst: float = 0.5

    @classmethod
    def perfect(cls) -> ErrorModel:
        return cls(0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0)

    def to_dict(self) -> dict:
        return asdict(self)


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
        still_speed: [m/s] the intended motion counts as at rest below this speed.
        home_offset: (3,) [m, camera frame] where the relaxed hand sits relative to the image
            centre at `home_depth` (two hands: one to each side).
        seed: the random stream of the error model.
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
        still_speed: float = 0.03,
        fps: float = 30.0,
        seed: int = 0,
        home_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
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
        e = self.errors
        self._bias2d = self.rng.normal(0.0, e.pixel_bias_px, (21, 2))
        self._bias3d = self.rng.normal(0.0, e.shape_noise_m, (21, 3))
        self._shape_bias = self.rng.normal(0.0, e.shape_bias_m, (21, 3))  # hand frame
        self._shape_bias[0] = 0.0
        self._scale_err = 1.0 + float(self.rng.normal(0.0, e.scale_error))
        self._dropping = False
        self._anchor: tuple[NDArray, NDArray, NDArray, NDArray] | None = None
        self._correction = np.zeros(3)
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
    ) -> None:
        """What the operator wants the robot to do now, and (optionally) where it sees it.

        A person corrects a robot that came to rest off target, not one still on its way: the
        correction integrates the error only while the intended position is (nearly) still.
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
        self._intent = (target, np.asarray(target_rot, float), closure)

    def __iter__(self) -> SyntheticOperator:
        return self

    def __next__(self) -> HandFrame | None:
        self.t += self.dt
        pos, rot = self._human_wrist()
        self.closure = 0.0 if self._intent is None else float(np.clip(self._intent[2], 0, 1))
        self.truth = WristPose(pos, rot)
        kp = self.hand.keypoints(grasp_pose(self.closure), rot, pos)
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
        d_rot = tr @ rr0.T
        rot = r_cb @ d_rot @ r_cb.T @ hr0
        return pos, SO3.from_matrix(rot).as_matrix()

    def _detect(self, keypoints_cam: NDArray) -> HandFrame | None:
        e = self.errors
        a = np.exp(-self.dt / max(e.bias_tau_s, 1e-6))
        s = np.sqrt(1.0 - a * a)
        self._bias2d = a * self._bias2d + s * self.rng.normal(0.0, e.pixel_bias_px, (21, 2))
        self._bias3d = a * self._bias3d + s * self.rng.normal(0.0, e.shape_noise_m, (21, 3))
        jitter = self.rng.normal(0.0, e.pixel_jitter_px, (21, 2))
        drop = self.rng.random() < (e.drop_burst if self._dropping else e.drop_prob)
        self._dropping = bool(drop)
        if drop or np.any(keypoints_cam[:, 2] < 0.05):
            return None
        frame = hand_frame_from_keypoints(
            keypoints_cam, self.intrinsics, self.handedness, t=self.t, score=0.95
        )
        weight = np.ones((21, 1))
        weight[list(_WEAK_LANDMARKS)] = 1.5
        extent = np.ptp(frame.landmarks_2d, axis=0).max()
        weight *= extent / 256.0  # the error model is stated for a 256-px hand
        l2 = frame.landmarks_2d + weight * (self._bias2d + jitter)
        rot = self.truth.rotation if self.truth is not None else np.eye(3)
        l3 = frame.landmarks_3d * self._scale_err + self._bias3d + self._shape_bias @ rot.T
        l3 = l3 - l3[0]
        w, h = frame.image_size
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
        }
