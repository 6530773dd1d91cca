"""The OAT interface for two arms: both of an operator's hands, each through its own pipeline.

    SyntheticTwoHands.act(obs) ─action─▶ Step(action, hands=(arm0: right hand, arm1: left hand))
        per arm: the frame its pipeline got, its wrist estimate, its clutch ─▶ human.<arm>.*

What `collect --task handover` (any two-arm task) drives: the episode loop (`collect.loop`)
and the recorder see an `Interface` like every other; each `Step` carries one `HandSignal`
per arm, which the recorder stores as `human.arm0.*` / `human.arm1.*`. The hands' source is
the two-handed synthetic operator (`collect.two_hands.SyntheticTwoHands`, through
`TwoHandOAT`); a two-hand camera source is not there yet (docs/architecture.md).
"""

from __future__ import annotations

import sys
from typing import Any

from collect.interfaces import HandSignal, Step
from collect.two_hands import HAND_OF_ARM, SyntheticTwoHands
from oat_teleop.types import CameraIntrinsics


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
        frames = self.operator.oat.last_frames
        hands = tuple(
            HandSignal(frame, p.last_wrist if frame is not None else None, p.engaged)
            for frame, p in zip(frames, self.pipelines, strict=True)
        )
        timings = {f"arm{i}": dict(p.timings) for i, p in enumerate(self.pipelines)}
        return Step(
            action=action,
            engaged=all(h.engaged for h in hands),
            info={"timings": timings},
            hands=hands,
        )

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


def build_two_hand_interface(args: Any, env: Any) -> tuple[TwoHandInterface, bool]:
    """(interface, realtime) of `collect`'s options for a two-arm env (`collect.cli.run`
    calls it where it calls `collect.session.build_interface` for one arm; kept out of
    `session`, which `collect.two_hands` imports). `collect.cli.validate_args` has refused
    what two hands cannot do yet (another interface or source, one-hand pipeline options).
    The synthetic hands are seen by `VIRTUAL_CAMERA`; their pipelines get the focal guess, as
    in `collect.two_hands` and its benchmark."""
    from collect.session import VIRTUAL_CAMERA

    if args.source == "auto":
        print(
            "collect: --source auto -> synthetic (two hands: no two-hand camera source yet; "
            "the two-handed synthetic operator demonstrates)",
            file=sys.stderr,
        )
    iface = TwoHandInterface(env, VIRTUAL_CAMERA, args.camera_placement, args.scale)
    return iface, bool(args.realtime)
