"""The OAT pipeline: one HandFrame (or None) in, one TeleopCommand out.

    HandFrame ─▶ WristEstimator (Eq. 2 + palm plane) ─▶ One Euro ─▶ GraspStabilizer (Eq. 3-4)
        │                                                                              │
        └──────▶ HandRetargeter (Eq. 1) ─ hand ctrl ──────────┐        CameraToRobotMapping
                                                              ▼          (clutch, scale)
                                                         TeleopCommand ◀──────┘

No frame or an invalid estimate holds the last command; after `no_hand_timeout_frames` missing
frames the clutch disengages. An engage request anchors on the next valid estimate (human wrist +
the robot's current ee pose), so a returning hand never makes the robot jump. Each stage is timed
per frame (`timings`, seconds); `settings()` is a plain dict to save beside a dataset.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_teleop.filters import (
    ROTATION_ONE_EURO,
    OneEuroConfig,
    OneEuroFilter,
    RotationOneEuroFilter,
)
from oat_teleop.mapping import CameraToRobotMapping, MappingConfig, Placement
from oat_teleop.retarget import HandRetargeter, RetargetConfig, load_config
from oat_teleop.stabilize import GraspStabilizer, StabilizerConfig
from oat_teleop.types import CameraIntrinsics, HandFrame, TeleopCommand, WristPose
from oat_teleop.wrist import WristEstimator

STAGES = ("wrist", "retarget", "filter", "stabilize", "mapping", "total")


@dataclass(frozen=True)
class PipelineConfig:
    """no_hand_timeout_frames: consecutive frames without a valid hand before disengaging;
    warmup_frames: valid estimates needed before an engage request anchors (the paper starts
    once the estimate settles); hand_follows_when_disengaged: keep retargeting the fingers
    while the clutch is open (the wrist holds either way)."""

    no_hand_timeout_frames: int = 15
    warmup_frames: int = 3
    hand_follows_when_disengaged: bool = False

    def __post_init__(self) -> None:
        if self.no_hand_timeout_frames < 1 or self.warmup_frames < 0:
            raise ValueError(
                "need no_hand_timeout_frames >= 1 and warmup_frames >= 0; got "
                f"{self.no_hand_timeout_frames}, {self.warmup_frames}"
            )


class TeleopPipeline:
    """Composes the OAT stages; `step(frame, robot_ee_pose) -> TeleopCommand`.

    Args:
        estimator: wrist pose from one frame.
        retargeter: hand targets from the landmarks (in the estimated palm frame).
        mapping: camera -> robot clutch mapping (default: front webcam, scale 1).
        stabilizer: grasp stabilization (None disables it).
        filter_config: One Euro filter on the wrist position before stabilization (None: off).
        rotation_filter_config: the same for the wrist rotation (beta in s/rad).
        config: timeouts and warm-up.
    """

    def __init__(
        self,
        estimator: WristEstimator,
        retargeter: HandRetargeter,
        mapping: CameraToRobotMapping | None = None,
        stabilizer: GraspStabilizer | None = None,
        filter_config: OneEuroConfig | None = OneEuroConfig(),  # noqa: B008 - frozen value
        config: PipelineConfig | None = None,
        rotation_filter_config: OneEuroConfig | None = ROTATION_ONE_EURO,
    ) -> None:
        self.estimator = estimator
        self.retargeter = retargeter
        self.mapping = mapping or CameraToRobotMapping(MappingConfig())
        self.stabilizer = stabilizer
        self.filter_config = filter_config
        self.rotation_filter_config = rotation_filter_config
        self._pos_filter = OneEuroFilter(filter_config) if filter_config else None
        self._rot_filter = (
            RotationOneEuroFilter(rotation_filter_config) if rotation_filter_config else None
        )
        self.config = config or PipelineConfig()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """A new episode: every stage restarts, the clutch opens, the command is forgotten."""
        self.estimator.reset()
        self.retargeter.reset()
        self.mapping.reset()
        if self.stabilizer is not None:
            self.stabilizer.reset()
        for f in (self._pos_filter, self._rot_filter):
            if f is not None:
                f.reset()
        self._engage_requested = False
        self._missing = 0
        self._valid_streak = 0
        self._hold: tuple[NDArray, NDArray] | None = None
        self._hand = self.retargeter.ctrl(self.retargeter.q)
        self.last_command: TeleopCommand | None = None
        self.last_wrist: WristPose | None = None  # raw estimate of the last frame (camera frame)
        self.last_stabilized: WristPose | None = None  # after stabilization and filtering
        self.timings: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        self.num_frames = 0
        self.num_missing = 0
        self.num_invalid = 0
        self.num_retarget_errors = 0

    @property
    def engaged(self) -> bool:
        return self.mapping.engaged

    @property
    def robot_anchor(self) -> tuple[NDArray, NDArray] | None:
        """Robot (position, rotation) captured when the clutch engaged; None while open."""
        return self.mapping.robot_anchor

    def engage(self) -> None:
        """Request the clutch; it anchors on the next valid estimate (idempotent)."""
        if not self.mapping.engaged:
            self._engage_requested = True

    def disengage(self) -> None:
        """Open the clutch now: the robot holds its last command."""
        self._engage_requested = False
        self.mapping.disengage()

    # ------------------------------------------------------------------ the call
    def step(
        self, frame: HandFrame | None, robot_ee_pose: tuple[NDArray, NDArray]
    ) -> TeleopCommand:
        """One control step. robot_ee_pose: the robot's current (position (3,), rotation (3, 3))
        in the base frame. Never returns NaN; holds on a missing or invalid frame."""
        t_start = time.perf_counter()
        timings = dict.fromkeys(STAGES, 0.0)
        ee_pos = np.asarray(robot_ee_pose[0], dtype=np.float64).reshape(3)
        ee_rot = np.asarray(robot_ee_pose[1], dtype=np.float64).reshape(3, 3)
        if not (np.all(np.isfinite(ee_pos)) and np.all(np.isfinite(ee_rot))):
            raise ValueError("robot_ee_pose must be finite (position (3,), rotation (3, 3))")
        if self._hold is None:
            self._hold = (ee_pos.copy(), ee_rot.copy())
        self.num_frames += 1
        wrist = None
        if frame is not None:
            t0 = time.perf_counter()
            wrist = self.estimator.estimate(frame)
            timings["wrist"] = time.perf_counter() - t0
            self.last_wrist = wrist
            if not wrist.valid:
                self.num_invalid += 1
                wrist = None
        else:
            self.num_missing += 1
            self.last_wrist = None
        if wrist is None:
            cmd = self._on_missing()
        else:
            cmd = self._on_valid(frame, wrist, ee_pos, ee_rot, timings)
        self.last_command = cmd
        timings["total"] = time.perf_counter() - t_start
        self.timings = timings
        return cmd

    def _on_missing(self) -> TeleopCommand:
        self._missing += 1
        self._valid_streak = 0
        if self._missing > self.config.no_hand_timeout_frames and self.mapping.engaged:
            self.mapping.disengage()
            # the hand is gone: restart the estimator, filters and stabilizer so that it
            # returns cleanly
            self._restart_smoothing()
            self._engage_requested = True  # re-anchor as soon as the hand is back
        return self._command(engaged=self.mapping.engaged)

    def _restart_smoothing(self) -> None:
        self.estimator.reset()  # the velocity term must not pull a returning hand
        if self.stabilizer is not None:
            self.stabilizer.reset()
        for f in (self._pos_filter, self._rot_filter):
            if f is not None:
                f.reset()

    def _on_valid(
        self,
        frame: HandFrame,
        wrist: WristPose,
        ee_pos: NDArray,
        ee_rot: NDArray,
        timings: dict[str, float],
    ) -> TeleopCommand:
        self._missing = 0
        self._valid_streak += 1
        t = frame.t
        t0 = time.perf_counter()
        hand = None
        try:
            hand = self.retargeter.retarget(frame.landmarks_3d, wrist.rotation, frame.handedness)
        except ValueError:
            self.num_retarget_errors += 1
        if hand is not None and not np.all(np.isfinite(hand)):
            self.num_retarget_errors += 1
            hand = None
        timings["retarget"] = time.perf_counter() - t0

        # low-pass first, then the stabilizer holds the smoothed pose (its held value is then
        # not a single noisy sample)
        t0 = time.perf_counter()
        pose = wrist
        if self._pos_filter is not None or self._rot_filter is not None:
            pos = self._pos_filter(pose.position, t) if self._pos_filter else pose.position
            rot = self._rot_filter(pose.rotation, t) if self._rot_filter else pose.rotation
            pose = WristPose(pos, rot)
        timings["filter"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        if self.stabilizer is not None:
            if self.stabilizer.config.signal == "landmarks":
                signal = frame.landmarks_3d @ wrist.rotation  # palm frame
            else:
                signal = self.retargeter.q
            pose = self.stabilizer.stabilize(pose, signal, t)
        self.last_stabilized = pose
        timings["stabilize"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        if (
            self._engage_requested
            and not self.mapping.engaged
            and self._valid_streak > self.config.warmup_frames
        ):
            self.mapping.engage(pose, ee_pos, ee_rot)
            self._engage_requested = False
        engaged = self.mapping.engaged
        if (engaged or self.config.hand_follows_when_disengaged) and hand is not None:
            self._hand = hand
        if engaged:
            pos, rot = self.mapping.map(pose)
            if np.all(np.isfinite(pos)) and np.all(np.isfinite(rot)):
                self._hold = (pos, rot)
        timings["mapping"] = time.perf_counter() - t0
        return self._command(engaged=engaged)

    def _command(self, engaged: bool) -> TeleopCommand:
        if self._hold is None:  # unreachable: step() sets it on the first call
            raise RuntimeError("no pose to hold yet: call step() with the robot's ee pose")
        pos, rot = self._hold
        return TeleopCommand(pos, rot, self._hand, engaged)

    # ------------------------------------------------------------------ settings
    def settings(self) -> dict:
        """Everything that shapes the commands, as plain data (save it beside a dataset)."""
        return {
            "wrist": self.estimator.settings(),
            "retarget": self.retargeter.settings(),
            "stabilizer": None if self.stabilizer is None else self.stabilizer.settings(),
            "filter": None if self.filter_config is None else asdict(self.filter_config),
            "rotation_filter": None
            if self.rotation_filter_config is None
            else asdict(self.rotation_filter_config),
            "mapping": self.mapping.settings(),
            "pipeline": asdict(self.config),
        }


def build_pipeline(
    intrinsics: CameraIntrinsics,
    hand_model: mujoco.MjModel,
    retarget: str | Path | RetargetConfig,
    ctrl_from_q: Callable[[NDArray], NDArray] | None = None,
    placement: Placement = "front",
    position_scale: float = 1.0,
    rotation_scale: float = 1.0,
    stabilizer: StabilizerConfig | None = StabilizerConfig(),  # noqa: B008 - frozen value
    filter_config: OneEuroConfig | None = OneEuroConfig(),  # noqa: B008 - frozen value
    config: PipelineConfig | None = None,
    rotation_filter_config: OneEuroConfig | None = ROTATION_ONE_EURO,
    **estimator_kwargs: float,
) -> TeleopPipeline:
    """The default pipeline for a robot hand: `retarget` is the robot's retarget config, by
    robot name (a shipped `oat_teleop/retarget/configs/<name>.yaml`), YAML path or value;
    `hand_model` and `ctrl_from_q` come from the robot (e.g. `oat_envs.ROBOTS[name]
    .hand_model()` / `.hand_ctrl_from_q`)."""
    rt_config = retarget if isinstance(retarget, RetargetConfig) else load_config(retarget)
    return TeleopPipeline(
        WristEstimator(intrinsics, **estimator_kwargs),
        rt_config.build(hand_model, ctrl_from_q),
        CameraToRobotMapping(
            MappingConfig.for_placement(
                placement, position_scale=position_scale, rotation_scale=rotation_scale
            )
        ),
        None if stabilizer is None else GraspStabilizer(stabilizer),
        filter_config,
        config,
        rotation_filter_config,
    )
