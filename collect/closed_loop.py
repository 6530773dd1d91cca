"""Closed-loop sources: a hand source that must be told, each step, what the robot is meant to do.

A source kind declares it (`oat_teleop.sources.SourceKind.closed_loop`: the synthetic
operator). Whoever runs the env feeds it, here: the OAT interface calls a `ClosedLoop` before
each frame and when the clutch engages, and reads its measurements; it never asks which
source it drives.

    env ─▶ ExpertIntent: the scripted expert's wrist target + grasp closure ─▶ operator.command
                         ─▶ next(operator) ─HandFrame─▶ the OAT pipeline (as from a camera)
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from collect.interfaces import ExpertPlan
from oat_teleop.types import WristPose


class ClosedLoop(Protocol):
    """The feedback a closed-loop source needs from the loop that runs the env."""

    def reset(self, env: Any, obs: dict, seed: int | None) -> None:
        """A new episode of `env` (after `env.reset`)."""

    def before_frame(self, env: Any, obs: dict) -> None:
        """Tell the source what the robot is meant to do before its next frame is read."""

    def engaged(self, robot_anchor: tuple[NDArray, NDArray]) -> None:
        """The clutch (re-)engaged with the robot at `robot_anchor` (position, rotation)."""

    def measure(self, wrist: WristPose | None) -> dict[str, float]:
        """Per-step measurements against the source's truth (never fed back), for `info`."""

    def settings(self) -> dict:
        """The parameters to save beside the dataset."""


class ExpertIntent:
    """Drives the synthetic operator (`oat_teleop.sources.synthetic.SyntheticOperator`) from
    the env's scripted expert: each step the expert's intended wrist pose and grasp closure,
    and the robot pose the operator sees; the operator re-anchors its hand when the clutch
    engages, as a person who sees the robot follow again would.

    Attributes:
        wrist_errors: per frame of the episode, |estimated - true| wrist position [m] (camera
            frame): what the pipeline's wrist estimate got wrong, measured only.
    """

    def __init__(self, operator: Any) -> None:
        self.operator = operator
        self.plan = ExpertPlan()
        self.wrist_errors: list[float] = []

    def reset(self, env: Any, obs: dict, seed: int | None) -> None:
        self.operator.reset(seed)
        self.plan.reset(env)
        self.wrist_errors = []

    def before_frame(self, env: Any, obs: dict) -> None:
        ee_pos, _ = env.unwrapped.ee_pose()
        pos, rot, _ = self.plan.intent(obs)
        self.operator.command(pos, rot, self.plan.closure, robot_pos=ee_pos)

    def engaged(self, robot_anchor: tuple[NDArray, NDArray]) -> None:
        self.operator.engage(*robot_anchor)

    def measure(self, wrist: WristPose | None) -> dict[str, float]:
        truth = self.operator.truth
        if wrist is None or not wrist.valid or truth is None:
            return {}
        error = float(np.linalg.norm(wrist.position - truth.position))
        self.wrist_errors.append(error)
        return {"wrist_error_m": error}

    def settings(self) -> dict:
        return {"synthetic_operator": self.operator.settings()}
