"""OAT: optimisation-based hand retargeting and wrist pose estimation from one RGB camera.

    HandSource ─HandFrame─▶ WristEstimator (Eq. 2) ─▶ GraspStabilizer (Eq. 3-4) ─▶ mapping ─┐
                       └──▶ HandRetargeter (Eq. 1) ─────────────────────────────────────┴▶ command

`oat_teleop.pipeline.build_pipeline(...)` composes the stages; `oat_teleop.sources.open_source`
gives the HandFrame streams (MediaPipe on a webcam/video/images, replay, the synthetic
operator). This package never imports `oat_envs` or `collect`.
"""

from oat_teleop.types import CameraIntrinsics, HandFrame, TeleopCommand, WristPose

__all__ = ["CameraIntrinsics", "HandFrame", "TeleopCommand", "WristPose"]
