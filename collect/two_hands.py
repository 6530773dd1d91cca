"""Two hands, two arms: one camera's hand detections -> per hand its own OAT pipeline -> its arm.

    detections (both hands, any order) ─▶ HandTracker ─▶ {"right": frame, "left": frame}
        right hand ─▶ TeleopPipeline (wrist, retarget, stabiliser, clutch) ─▶ arm0 block ┐
        left hand  ─▶ TeleopPipeline (its own state and clutch)            ─▶ arm1 block ┴▶ action

The operator's right hand drives `arm0` (the right arm seen from behind the arms), the left
hand `arm1` (`HAND_OF_ARM`). Each pipeline engages on its own: a hand that leaves the view
opens only its own clutch and re-anchors when it returns.

`SyntheticTwoHands` is the two-handed synthetic operator: one simulated person
(`collect.operators`: a delayed, noisy view of both arms and the objects, the env's two-arm
plan run on that view, reaction time, correction by eye) with two `SyntheticOperator` hands,
one to each side of the image. Each hand is told its arm's intent and where the person
believes that arm's fingers are; their frames are merged into one detection list as a
two-hand detector reports them (shuffled) and run through `TwoHandOAT` exactly as camera
frames would be. Beyond the one-handed `collect.closed_loop.OperatorIntent` it watches the
grasp centre and the gripper's orientation rather than the wrist flange (a few degrees of
wrist rotation error move a 2F-85's fingers by centimetres).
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
#: per task, the arms whose hand opens wide ("wide" grasp: thumb spread, thumb-index ~13.4 cm)
#: rather than relaxed, where the object leaves an open parallel gripper little clearance: a
#: relaxed flat hand (~10.4 cm; the 2F-85 retarget's full-open spread is ~10.5 cm) leaves the
#: jaws at ctrl 31/255, and with the detector's shape error 30-70/255, the pads ~1 cm inside
#: their full opening: on LiftBox's 6 cm box 2-6 mm each side instead of 12.5 mm, on
#: Handover's 3.5 cm bar ~1 cm instead of 2.5 cm. A person sees the jaws half open over the
#: object on the live view and opens the hand wider. On Handover only the receiving hand
#: (arm1, closing on a bar end that the other hand holds in the air and moves): arm0 picks
#: the bar off the table with the relaxed hand (both hands wide, seeds 0-5 gave 2/6 against
#: 5/6, arm0 losing the bar as it lifted).
WIDE_OPEN_ARMS: dict[str, tuple[int, ...]] = {"LiftBox": (0, 1), "Handover": (1,)}


class TwoHandOAT:
    """Per arm its own pipeline, fed the tracker's frame for that arm's hand."""

    def __init__(self, pipelines: list[Any], tracker: HandTracker | None = None) -> None:
        self.pipelines = pipelines
        self.tracker = tracker or HandTracker()
        #: per arm, whether its clutch may engage when its hand is seen (a person's master and
        #: arm clutch keys; False opens it now: that arm holds its last command while the other
        #: follows its hand)
        self.want_engaged: list[bool] = [True] * len(pipelines)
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
        for i, (hand, pipeline, ee) in enumerate(
            zip(HAND_OF_ARM, self.pipelines, ee_poses, strict=True)
        ):
            frame = slots[hand]
            want = self.want_engaged[i]
            if want and frame is not None and not pipeline.engaged:
                pipeline.engage()
            elif not want and pipeline.engaged:
                pipeline.disengage()
            cmd = pipeline.step(frame, ee)
            commands.append((cmd.wrist_position, cmd.wrist_rotation, cmd.hand))
            frames.append(frame)
        self.last_frames = frames
        return layout.pack_arms(commands), frames


class SyntheticTwoHands:
    """The two-handed synthetic operator through `TwoHandOAT` (see the module docstring).

    One simulated person (`collect.operators`: a delayed, noisy view of the scene, the task's
    two-arm plan run on it, reaction time) with two hands: each hand is told its arm's intent
    and where the person believes that arm is (the arm it sees, moved on by its own intent
    since that frame: an efference copy), and anchors on the arm *as it sees it* when its
    clutch engages, exactly as the one-handed `collect.closed_loop.OperatorIntent`.

    Args:
        env: a two-arm env (`oat_envs.BimanualEnv`).
        camera: the operator's (virtual) camera.
        intrinsics: what the pipelines are given; default the paper's uncalibrated guess for
            the camera's image size (what a user without `--intrinsics` has).
        errors: the detector error model; default `ErrorModel.mild()`, the one `collect`'s
            demonstrating operator uses.
        operator_model: the simulated person (default `OperatorModel()`).
        rest_out_of_view: the person lowers a hand out of the camera's view while its arm is
            to hold still (the plan gives it no goal: arm1 while arm0 picks, arm0 while arm1
            takes the bar from it, the waiting hand during a LiftBox hop). The arm then holds
            its last command exactly (the OAT clutch opens when the hand leaves the view;
            the hand's last grasp is kept) instead of following that hand's detector noise
            (+-1-2 cm at rest, the handed-over bar +-3-4 cm in height); the hand comes back
            into view when its arm moves again and the clutch re-anchors without a jump.
            False: both hands stay in view all episode.
    """

    def __init__(
        self,
        env: Any,
        camera: CameraIntrinsics,
        placement: str = "below",
        scale: float = 2.5,
        seed: int = 0,
        intrinsics: CameraIntrinsics | None = None,
        errors: Any = None,
        operator_model: Any = None,
        rest_out_of_view: bool = True,
    ) -> None:
        from collect.operators import OperatorModel, Planner
        from collect.session import make_synthetic_operator, robot_pipeline
        from oat_teleop.mapping import base_R_camera_for
        from oat_teleop.sources.synthetic import ErrorModel

        u = env.unwrapped
        self.env = env
        self.camera = camera
        self.intrinsics = intrinsics or CameraIntrinsics.default_guess(camera.width, camera.height)
        self.errors = errors or ErrorModel.mild()
        self.model = operator_model or OperatorModel()
        self.plan = Planner(self.model)
        self.rest_out_of_view = bool(rest_out_of_view)
        self.operators = []
        pipelines = []
        camera_r_base = base_R_camera_for(placement).T
        for i, (arm, hand) in enumerate(zip(u.arms, HAND_OF_ARM, strict=True)):
            # Each hand rests to its arm's side of the image (the arms' bases along world y).
            side = camera_r_base @ np.array([0.0, np.sign(arm.base_pos[1]), 0.0])
            side[2] = 0.0
            side *= HOME_SIDE / max(float(np.linalg.norm(side)), 1e-9)
            self.operators.append(
                make_synthetic_operator(
                    camera,
                    placement,
                    scale,
                    seed=seed,
                    errors=self.errors,
                    operator_model=self.model,
                    handedness=hand,
                    home_offset=tuple(side),
                    home_depth=HOME_DEPTH,
                    grasp=self._grasp(u.task.name, i, arm.robot.end_effector),
                )
            )
            pipelines.append(robot_pipeline(arm.robot, self.intrinsics, placement, scale))
        self.oat = TwoHandOAT(pipelines)
        self.rng = np.random.default_rng(seed)
        self._was_engaged = [False] * len(pipelines)
        self.wrist_errors: list[list[float]] = [[] for _ in pipelines]
        self._tcp_offsets = [np.asarray(a.robot.grasp.tcp_offset, float) for a in u.arms]

    @staticmethod
    def _grasp(task: str, arm: int, end_effector: str) -> str:
        """The human grasp arm `arm`'s hand makes (`WIDE_OPEN_ARMS`, else the one-handed
        operator's)."""
        from collect.session import HUMAN_GRASP

        if arm in WIDE_OPEN_ARMS.get(task, ()) and end_effector == "parallel_gripper":
            return "wide"
        return HUMAN_GRASP[end_effector]

    @property
    def expert(self) -> Any:
        """The task plan the person follows (run on its perceived scene)."""
        return self.plan.expert

    def reset(self, seed: int) -> None:
        for i, op in enumerate(self.operators):
            op.reset(seed * 2 + i)
        self.oat.reset()
        self.plan.reset(self.env, seed)
        self.rng = np.random.default_rng(seed)
        self._was_engaged = [False] * len(self.operators)
        self.wrist_errors = [[] for _ in self.operators]

    def act(self, obs: dict) -> NDArray:
        del obs  # the person looks at the scene (`plan.perception`), not at the env's state
        u = self.env.unwrapped
        intents = self.plan.step_arms(self.env)
        resting = self.plan.expert.holding()
        then = self.plan.intents_seen()
        seen = self.plan.perception
        detections = []
        for i, (op, (pos, rot, closure)) in enumerate(zip(self.operators, intents, strict=True)):
            robot_pos, robot_rot = self._believed(i, pos, rot, then[i])
            op.command(pos, rot, closure, robot_pos=robot_pos, robot_rot=robot_rot)
            frame = next(op)
            if frame is not None and not (self.rest_out_of_view and resting[i]):
                detections.append(frame)
        self.rng.shuffle(detections)  # a detector reports the hands in no fixed order
        ee = [u.ee_pose(i) for i in range(len(self.operators))]  # the robot's own state
        action, _ = self.oat.step(detections, ee, u.layout)
        for i, (op, p) in enumerate(zip(self.operators, self.oat.pipelines, strict=True)):
            if p.engaged and not self._was_engaged[i]:
                op.engage(*seen.ee_pose(i))  # the hand re-anchors on the arm as it sees it
            self._was_engaged[i] = p.engaged
            wrist, truth = p.last_wrist, op.truth
            if wrist is not None and wrist.valid and truth is not None:
                self.wrist_errors[i].append(float(np.linalg.norm(wrist.position - truth.position)))
        return action

    def _believed(
        self, arm: int, pos: NDArray, rot: NDArray, then: tuple[NDArray, NDArray, float]
    ) -> tuple[NDArray, NDArray]:
        """Where the person believes arm `arm`'s wrist is, as the wrist the intent (`pos`,
        `rot`) would need for the gripper it sees: it watches the fingers (the grasp centre,
        15 cm beyond the wrist on the 2F-85, where a few degrees of wrist rotation error
        move them by centimetres) and the gripper's orientation on its delayed view, moved on
        by what it intended since that frame (the efference copy)."""
        seen_p, seen_r = self.plan.perception.ee_pose(arm)
        off = self._tcp_offsets[arm]
        then_p, then_r = then[0], then[1]
        believed_rot = rot @ then_r.T @ seen_r
        believed_tcp = seen_p + seen_r @ off + (pos + rot @ off) - (then_p + then_r @ off)
        return believed_tcp - rot @ off, believed_rot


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
