"""The OAT interface for two arms: both of an operator's hands, each through its own pipeline.

    SyntheticTwoHands.act(obs) ─action─▶ Step(action, hands=(arm0: right hand, arm1: left hand))
        per arm: the frame its pipeline got, its wrist estimate, its clutch ─▶ human.<arm>.*

    camera (webcam / video / images, `DetectorConfig(all_hands=True)`) ─list[HandFrame]─▶
        TwoHandOAT (HandTracker: each hand to its arm) ─action─▶ Step(action, hands=...)

What `collect --task handover` (any two-arm task) drives: the episode loop (`collect.loop`)
and the recorder see an `Interface` like every other; each `Step` carries one `HandSignal`
per arm, which the recorder stores as `human.arm0.*` / `human.arm1.*`. The hands come from
the two-handed synthetic operator (`TwoHandInterface`: `collect.two_hands.SyntheticTwoHands`,
through `TwoHandOAT`) or from a camera that reports every hand in view
(`TwoHandCameraInterface`: a person at a webcam, or a video of both hands).
"""

from __future__ import annotations

import sys
from typing import Any

from collect.interfaces import HandSignal, Step
from collect.two_hands import HAND_OF_ARM, SyntheticTwoHands
from oat_teleop.types import CameraIntrinsics


def two_hand_step(action: Any, frames: list, pipelines: list) -> Step:
    """The `Step` of a two-hand interface: per arm the frame its pipeline got, that pipeline's
    wrist estimate (None without a frame) and clutch; engaged when every arm's clutch is."""
    hands = tuple(
        HandSignal(frame, p.last_wrist if frame is not None else None, p.engaged)
        for frame, p in zip(frames, pipelines, strict=True)
    )
    timings = {f"arm{i}": dict(p.timings) for i, p in enumerate(pipelines)}
    return Step(
        action=action,
        engaged=all(h.engaged for h in hands),
        info={"timings": timings},
        hands=hands,
    )


class TwoHandInterface:
    """Two hands drive two arms (see the module docstring)."""

    name = "oat"
    operated_by_person = False  # the synthetic operator: no person, no real-time pacing

    def __init__(
        self,
        env: Any,
        intrinsics: CameraIntrinsics,
        placement: str = "below",
        scale: float = 2.5,
        seed: int = 0,
    ) -> None:
        self.operator = SyntheticTwoHands(env, intrinsics, placement, scale, seed)
        # What the pipelines estimate with (the uncalibrated guess, as a webcam without
        # --intrinsics gets), so a recorded wrist projects through the recorded intrinsics.
        self.intrinsics = self.operator.intrinsics
        self.placement = placement
        self.scale = scale
        self.env = env

    @property
    def pipelines(self) -> list[Any]:
        return self.operator.oat.pipelines

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        self.env = env
        self.operator.reset(0 if seed is None else int(seed))

    def act(self, obs: dict) -> Step:
        action = self.operator.act(obs)
        return two_hand_step(action, self.operator.oat.last_frames, self.pipelines)

    def settings(self) -> dict:
        """What goes into oat_settings.json: the source, which hand drives which arm, and
        each arm's pipeline."""
        arms = self.env.unwrapped.layout.arm_names
        return {
            "interface": self.name,
            "source": "synthetic two hands",
            "hands": dict(zip(arms, HAND_OF_ARM, strict=True)),
            "camera_placement": self.placement,
            "scale": self.scale,
            "pipelines": {a: p.settings() for a, p in zip(arms, self.pipelines, strict=True)},
            "intrinsics": self.intrinsics.to_dict(),
            "virtual_camera": self.operator.camera.to_dict(),  # the synthetic hands' true camera
        }

    def close(self) -> None:
        """Nothing to release: the synthetic hands hold no camera or detector."""


class TwoHandCameraInterface:
    """Both hands of a person (or of a video) seen by one camera drive two arms.

    Every image's hands (`DetectorConfig.all_hands`) go through `TwoHandOAT`: the
    `HandTracker` keeps each hand on its arm when the hands cross or one is lost for a few
    frames; each hand has its own pipeline and clutch, engaged when the hand is seen and
    opened when it leaves the view (re-anchoring on its return). The clutch key (space) is
    the person's master switch: while it is open neither arm follows (a person starts with
    it open, as with one hand); a recording engages at once."""

    name = "oat"

    def __init__(
        self,
        env: Any,
        source: Any,
        intrinsics: CameraIntrinsics,
        operated_by_person: bool,
        placement: str = "below",
        scale: float = 2.5,
        spec: str = "",
    ) -> None:
        from collect.session import robot_pipeline
        from collect.two_hands import TwoHandOAT

        self.env = env
        self.source = source
        self.intrinsics = intrinsics
        self.operated_by_person = bool(operated_by_person)
        self.placement, self.scale, self.spec = placement, scale, spec
        arms = env.unwrapped.arms
        self.oat = TwoHandOAT([robot_pipeline(a.robot, intrinsics, placement, scale) for a in arms])
        self.want_engaged = not self.operated_by_person
        self.arm_engaged = [True] * len(arms)  # per arm, under the master clutch

    @property
    def pipelines(self) -> list[Any]:
        return self.oat.pipelines

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        self.env = env
        self.oat.reset()
        self.want_engaged = not self.operated_by_person
        self.arm_engaged = [True] * len(self.pipelines)

    def toggle_clutch(self) -> None:
        self.want_engaged = not self.want_engaged

    def toggle_arm_clutch(self, arm: int) -> None:
        """One arm's clutch (keys `1` / `2`): open, that arm holds its last command and grasp
        while the other hand drives on (a person freezes the arm holding an object still for
        a handover without moving that hand out of the camera's view); closed again, it
        re-anchors on the hand where it is now (no jump)."""
        if not 0 <= arm < len(self.arm_engaged):
            raise ValueError(f"arm {arm} out of range: this task has {len(self.arm_engaged)}")
        self.arm_engaged[arm] = not self.arm_engaged[arm]

    def act(self, obs: dict) -> Step:
        from collect.interfaces import StreamEnded

        u = self.env.unwrapped
        try:
            item = next(self.source)
        except StopIteration as e:
            raise StreamEnded("the hand source ended (camera lost, or end of file)") from e
        detections = item if isinstance(item, list) else ([] if item is None else [item])
        self.oat.want_engaged = [self.want_engaged and a for a in self.arm_engaged]
        ee = [u.ee_pose(i) for i in range(len(self.pipelines))]
        action, frames = self.oat.step(detections, ee, u.layout)
        step = two_hand_step(action, frames, self.pipelines)
        step.info["hands_detected"] = len(detections)
        return step

    def settings(self) -> dict:
        arms = self.env.unwrapped.layout.arm_names
        return {
            "interface": self.name,
            "source": self.spec,
            "hands": dict(zip(arms, HAND_OF_ARM, strict=True)),
            "camera_placement": self.placement,
            "scale": self.scale,
            "pipelines": {a: p.settings() for a, p in zip(arms, self.pipelines, strict=True)},
            "intrinsics": self.intrinsics.to_dict(),
        }

    def close(self) -> None:
        """Release the camera or file and MediaPipe."""
        close = getattr(self.source, "close", None)
        if close is not None:
            close()


def open_two_hand_camera(args: Any, env: Any) -> TwoHandCameraInterface:
    """`TwoHandCameraInterface` on `args.source` (webcam, video or images); raises ValueError
    or RuntimeError (the camera does not open) with a one-line message."""
    from collect.session import load_intrinsics, source_intrinsics
    from oat_teleop.sources import PrefetchSource, open_source, source_kind

    kind = source_kind(args.source)
    intrinsics = load_intrinsics(args.intrinsics) if args.intrinsics else None
    src = open_source(
        args.source,
        intrinsics=intrinsics,
        model=getattr(args, "hand_model", "full"),
        mirrored=getattr(args, "mirrored", False),
        all_hands=True,
    )
    cam = source_intrinsics(src, args.source, intrinsics)
    if getattr(args, "detector_thread", True):
        src = PrefetchSource(src, latest_only=kind.operated_by_person)
    return TwoHandCameraInterface(
        env, src, cam, kind.operated_by_person, args.camera_placement, args.scale, args.source
    )


def build_two_hand_interface(args: Any, env: Any) -> tuple[Any, bool]:
    """(interface, realtime) of `collect`'s options for a two-arm env (`collect.cli.run`
    calls it where it calls `collect.session.build_interface` for one arm; kept out of
    `session`, which `collect.two_hands` imports). `collect.cli.validate_args` has refused
    what two hands cannot do yet (another interface, a replay, one-hand pipeline options).
    A camera source (webcam, video, images) reports both hands of whoever is in view; the
    synthetic hands are seen by `VIRTUAL_CAMERA` and their pipelines get the focal guess, as
    in `collect.two_hands` and its benchmark."""
    from collect.session import VIRTUAL_CAMERA

    iface: Any = None
    if args.source == "auto":
        try:
            iface = open_two_hand_camera(_with(args, source="webcam:0"), env)
            print("collect: --source auto -> webcam:0 (both hands)", file=sys.stderr)
        except RuntimeError as e:
            print(
                "collect: --source auto -> synthetic (no webcam opened; the two-handed "
                f"synthetic operator demonstrates): {e}",
                file=sys.stderr,
            )
    elif args.source != "synthetic":
        iface = open_two_hand_camera(args, env)
    if iface is None:
        iface = TwoHandInterface(env, VIRTUAL_CAMERA, args.camera_placement, args.scale)
    return iface, iface.operated_by_person if args.realtime is None else args.realtime


def _with(args: Any, **changes: Any) -> Any:
    import argparse

    return argparse.Namespace(**{**vars(args), **changes})
