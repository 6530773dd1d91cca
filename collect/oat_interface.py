"""The OAT interface: a hand source through the OAT pipeline into env actions.

    HandSource ─HandFrame|None─▶ TeleopPipeline.step(frame, robot ee pose) ─TeleopCommand─▶ action
      ▲ (a closed-loop source only)
      └── ClosedLoop.before_frame: what the robot is meant to do (`collect.closed_loop`)

The interface does not know which source it reads: whether a person operates it and whether
it is a closed loop come from the source's declared kind (`collect.session` wires them).
"""

from __future__ import annotations

import sys
from typing import Any

from collect.closed_loop import ClosedLoop
from collect.interfaces import Step, StreamEnded
from oat_teleop.pipeline import TeleopPipeline
from oat_teleop.types import CameraIntrinsics


class OATInterface:
    """Drives the env from a HandSource through the OAT pipeline.

    Args:
        source: an iterator of `HandFrame | None` (a `HandSource`: webcam, video, replay, the
            synthetic operator).
        pipeline: the OAT pipeline (estimator, retargeter, stabilizer, camera→robot mapping).
        intrinsics: the camera intrinsics in use (for the live view's reprojection).
        operated_by_person: a person moves their hand in front of the camera: they engage
            the clutch with the clutch key; otherwise (a recording, the synthetic operator) it
            engages on the first valid frame of each episode.
        closed_loop: a closed-loop source's feedback (`collect.closed_loop.ClosedLoop`): told
            each step what the robot is meant to do, and when the clutch engages.
        spec: the source spec, written into a --record-stream recording's header.
    """

    name = "oat"

    def __init__(
        self,
        source: Any,
        pipeline: TeleopPipeline,
        intrinsics: CameraIntrinsics,
        operated_by_person: bool = False,
        closed_loop: ClosedLoop | None = None,
        calibrate_frames: int = 0,
        pipeline_factory: Any = None,
        record_stream: Any = None,
        spec: str = "oat",
    ) -> None:
        self.source = source
        self.pipeline = pipeline
        self.intrinsics = intrinsics
        self.operated_by_person = operated_by_person
        self.auto_engage = not operated_by_person
        self.closed_loop = closed_loop
        self.env: Any = None
        self.want_engaged = False
        # Self-calibration (paper III-D): the first `calibrate_frames` hand frames of the session
        # are collected with the clutch open, then the focal length is estimated jointly with
        # the wrist positions and, if it is observable, the pipeline is rebuilt with it.
        self.calibrate_frames = int(calibrate_frames)
        self.pipeline_factory = pipeline_factory
        self.calibration: Any = None
        self._calib_window: list = []
        # --record-stream: every HandFrame (or None) as it arrives, in the replay format, so a
        # session can be re-run through the pipeline offline (`--source replay:PATH`).
        self.stream_recorder = None
        if record_stream is not None:
            from oat_teleop.sources import Recorder

            self.stream_recorder = Recorder(
                record_stream,
                source=spec,
                intrinsics=intrinsics,
                image_size=(intrinsics.width, intrinsics.height),
            )

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        self.env = env
        self.pipeline.reset()
        self.want_engaged = False
        self._was_engaged = False
        if self.closed_loop is not None:
            self.closed_loop.reset(env, obs, seed)

    def toggle_clutch(self) -> None:
        self.want_engaged = not self.want_engaged

    def act(self, obs: dict) -> Step:
        u = self.env.unwrapped
        ee_pos, ee_rot = u.ee_pose()
        if self.closed_loop is not None:
            self.closed_loop.before_frame(self.env, obs)
        try:
            frame = next(self.source)
        except StopIteration as e:
            raise StreamEnded("the hand source ended (camera lost, or end of file)") from e
        if self.stream_recorder is not None:
            t = getattr(self.source, "last_t", None)
            self.stream_recorder.write(frame, t=frame.t if frame is not None else t)
        calibrating = self.calibration is None and self.calibrate_frames > 0
        if calibrating and frame is not None:
            self._calib_window.append(frame)
            if len(self._calib_window) >= self.calibrate_frames:
                self._finish_calibration()
                calibrating = False
        if self.auto_engage and not self.want_engaged and frame is not None and not calibrating:
            self.want_engaged = True
        if self.want_engaged != self.pipeline.engaged:
            if self.want_engaged:
                self.pipeline.engage()
            else:
                self.pipeline.disengage()
        cmd = self.pipeline.step(frame, (ee_pos, ee_rot))
        if self.closed_loop is not None and self.pipeline.engaged and not self._was_engaged:
            self.closed_loop.engaged(self.pipeline.robot_anchor)  # the clutch (re-)anchored
        self._was_engaged = self.pipeline.engaged
        action = u.layout.pack(cmd.wrist_position, cmd.wrist_rotation, cmd.hand)
        info: dict = {"timings": dict(self.pipeline.timings)}
        wrist = self.pipeline.last_wrist
        if self.closed_loop is not None:  # measurement only: never fed back into the pipeline
            info.update(self.closed_loop.measure(wrist))
        return Step(action=action, frame=frame, wrist=wrist, engaged=cmd.engaged, info=info)

    def close(self) -> None:
        """Release the source (camera, MediaPipe graphs) and flush the stream recording."""
        if self.stream_recorder is not None:
            self.stream_recorder.close()
        close = getattr(self.source, "close", None)
        if close is not None:
            close()

    def _finish_calibration(self) -> None:
        from oat_teleop.calibrate import FocalCalibrator

        result = FocalCalibrator(self.intrinsics).calibrate(self._calib_window)
        self.calibration = result
        print(f"collect: self-calibration: {result.summary()}", file=sys.stderr)
        if result.observable and self.pipeline_factory is not None:
            self.intrinsics = result.intrinsics
            self.pipeline = self.pipeline_factory(result.intrinsics)
        else:
            print(
                "collect: the focal length is poorly observable from these frames (tilt the "
                "hand, move it closer); keeping the current intrinsics",
                file=sys.stderr,
            )

    def settings(self) -> dict:
        out = {"interface": self.name, "pipeline": self.pipeline.settings()}
        if self.closed_loop is not None:
            out.update(self.closed_loop.settings())
        out["intrinsics"] = self.intrinsics.to_dict()
        if self.calibration is not None:
            out["calibration"] = {
                "summary": self.calibration.summary(),
                "focal_px": self.calibration.focal_px,
                "focal_std_px": self.calibration.focal_std_px,
                "observable": bool(self.calibration.observable),
            }
        return out
