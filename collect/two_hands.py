"""Two hands, two arms: one camera's hand detections -> per hand its own OAT pipeline -> its arm.

    detections (both hands, any order) ─▶ HandTracker ─▶ {"right": frame, "left": frame}
        right hand ─▶ TeleopPipeline (wrist, retarget, stabiliser, clutch) ─▶ arm0 block ┐
        left hand  ─▶ TeleopPipeline (its own state and clutch)            ─▶ arm1 block ┴▶ action

The operator's right hand drives `arm0` (the right arm seen from behind the arms), the left
hand `arm1` (`HAND_OF_ARM`). Each pipeline engages on its own: a hand that leaves the view
opens only its own clutch and re-anchors when it returns.

`SyntheticTwoHands` is the two-handed synthetic operator: two `SyntheticOperator`s (one per
hand, each to one side of the image) told each step what their arm should do by the env's
two-arm scripted expert, their frames merged into one detection list as a two-hand
detector reports them (shuffled), and run through `TwoHandOAT` exactly as camera frames
would be.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from oat_teleop.hand_tracker import HandTracker
from oat_teleop.types import CameraIntrinsics, HandFrame

HAND_OF_ARM: tuple[str, ...] = ("right", "left")  # arm0, arm1
HOME_SIDE = 0.08  # m: each synthetic hand's offset from the image centre at rest ...
HOME_DEPTH = 0.75  # m: ... and its distance from the camera (both hands stay in view)


class TwoHandOAT:
    """Per arm its own pipeline, fed the tracker's frame for that arm's hand."""

    def __init__(self, pipelines: list[Any], tracker: HandTracker | None = None) -> None:
        self.pipelines = pipelines
        self.tracker = tracker or HandTracker()
        self.engage_on_sight = True
        self.last_frames: list[HandFrame | None] = [None] * len(pipelines)  # per arm, last step

    def reset(self) -> None:
        self.tracker.reset()
        for p in self.pipelines:
            p.reset()

    def step(
        self, detections: list[HandFrame], ee_poses: list[tuple[NDArray, NDArray]], layout: Any
    ) -> tuple[NDArray, list[HandFrame | None]]:
        """(the env action, the frame each arm got) for this camera frame's detections."""
        slots = self.tracker.update(detections)
        commands, frames = [], []
        for hand, pipeline, ee in zip(HAND_OF_ARM, self.pipelines, ee_poses, strict=True):
            frame = slots[hand]
            if self.engage_on_sight and frame is not None and not pipeline.engaged:
                pipeline.engage()
            cmd = pipeline.step(frame, ee)
            commands.append((cmd.wrist_position, cmd.wrist_rotation, cmd.hand))
            frames.append(frame)
        self.last_frames = frames
        return layout.pack_arms(commands), frames


class SyntheticTwoHands:
    """The two-handed synthetic operator through `TwoHandOAT` (see the module docstring)."""

    def __init__(
        self,
        env: Any,
        intrinsics: CameraIntrinsics,
        placement: str = "below",
        scale: float = 2.5,
        seed: int = 0,
    ) -> None:
        from collect.session import robot_pipeline
        from oat_teleop.mapping import base_R_camera_for
        from oat_teleop.sources.synthetic import SyntheticOperator

        u = env.unwrapped
        self.env = env
        self.operators = []
        pipelines = []
        camera_r_base = base_R_camera_for(placement).T
        for arm, hand in zip(u.arms, HAND_OF_ARM, strict=True):
            robot = arm.robot
            # Each hand rests to its arm's side of the image (the arms' bases along world y).
            side = camera_r_base @ np.array([0.0, np.sign(arm.base_pos[1]), 0.0])
            side[2] = 0.0
            side *= HOME_SIDE / max(float(np.linalg.norm(side)), 1e-9)
            self.operators.append(
                SyntheticOperator(
                    intrinsics,
                    camera_R_base=camera_r_base,
                    position_scale=scale,
                    handedness=hand,  # type: ignore[arg-type]
                    seed=seed,
                    home_offset=tuple(side),
                    home_depth=HOME_DEPTH,
                )
            )
            pipelines.append(robot_pipeline(robot, intrinsics, placement, scale))
        self.oat = TwoHandOAT(pipelines)
        self.rng = np.random.default_rng(seed)
        self.expert: Any = None
        self._was_engaged = [False] * len(pipelines)

    def reset(self, seed: int) -> None:
        from oat_envs import make_expert

        u = self.env.unwrapped
        for i, op in enumerate(self.operators):
            op.reset(seed * 2 + i)
        self.oat.reset()
        self.expert = make_expert(self.env)
        self.rng = np.random.default_rng(seed)
        self._was_engaged = [False] * len(self.operators)
        grasps = [a.robot.grasp for a in u.arms]
        self._open = [np.asarray(g.open_ctrl, float) for g in grasps]
        self._span = [
            np.asarray(g.close_ctrl, float) - o for g, o in zip(grasps, self._open, strict=True)
        ]

    def act(self, obs: dict) -> NDArray:
        u = self.env.unwrapped
        intents = u.layout.unpack_arms(self.expert(obs))
        ee = [u.ee_pose(i) for i in range(len(self.operators))]
        detections = []
        for i, (op, (pos, rot, hand)) in enumerate(zip(self.operators, intents, strict=True)):
            span = self._span[i]
            closure = float((hand - self._open[i]) @ span / max(span @ span, 1e-12))
            op.command(pos, rot, float(np.clip(closure, 0.0, 1.0)), robot_pos=ee[i][0])
            frame = next(op)
            if frame is not None:
                detections.append(frame)
        self.rng.shuffle(detections)  # a detector reports the hands in no fixed order
        action, _ = self.oat.step(detections, ee, u.layout)
        for i, (op, p) in enumerate(zip(self.operators, self.oat.pipelines, strict=True)):
            if p.engaged and not self._was_engaged[i]:
                op.engage(*p.robot_anchor)  # the hand re-anchors with its clutch
            self._was_engaged[i] = p.engaged
        return action


def run_episode(operator: SyntheticTwoHands, seed: int) -> tuple[bool, int]:
    """One episode of the two-handed synthetic operator; (success, steps)."""
    env = operator.env
    obs, _ = env.reset(seed=seed)
    operator.reset(seed)
    for t in range(env.spec.max_episode_steps):
        obs, _, _, _, info = env.step(operator.act(obs))
        if info["is_success"]:
            return True, t + 1
    return False, env.spec.max_episode_steps
