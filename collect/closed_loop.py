"""Closed-loop sources: a hand source that must be told, each step, what the robot is meant to do.

A source kind declares it (`oat_teleop.sources.SourceKind.closed_loop`: the synthetic
operator). Whoever runs the env feeds it, here: the OAT interface calls a `ClosedLoop` before
each frame and when the clutch engages, and reads its measurements; it never asks which
source it drives.

    env ─▶ OperatorIntent: the simulated person (`collect.operators`): its delayed, noisy view
           of the scene, the task plan on it, reaction time ─▶ operator.command
                         ─▶ next(operator) ─HandFrame─▶ the OAT pipeline (as from a camera)
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from collect.operators import OperatorModel, Planner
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


class OperatorIntent:
    """Drives the synthetic operator (`oat_teleop.sources.synthetic.SyntheticOperator`) as the
    shared simulated person (`collect.operators`): each step the intent it plans on its
    delayed, noisy view of the scene, and where it believes the robot is (the robot it sees,
    moved on by how much its own intent moved since that frame: an efference copy). When the
    clutch engages it anchors its hand on the robot *as it sees it*, never on the pipeline's
    internal anchor.

    Attributes:
        wrist_errors: per frame of the episode, |estimated - true| wrist position [m] (camera
            frame): what the pipeline's wrist estimate got wrong, measured only.
    """

    def __init__(self, operator: Any, model: OperatorModel | None = None) -> None:
        self.operator = operator
        self.plan = Planner(model)
        self.wrist_errors: list[float] = []

    def reset(self, env: Any, obs: dict, seed: int | None) -> None:
        self.operator.reset(seed)
        self.plan.reset(env, seed)
        self.wrist_errors = []

    def before_frame(self, env: Any, obs: dict) -> None:
        pos, rot, closure = self.plan.step(env)
        seen, _ = self.plan.perception.ee_pose()
        believed = seen + (pos - self.plan.intent_seen()[0])
        self.operator.command(pos, rot, closure, robot_pos=believed)

    def engaged(self, robot_anchor: tuple[NDArray, NDArray]) -> None:
        del robot_anchor  # the pipeline's internal anchor: not what a person sees
        self.operator.engage(*self.plan.perception.ee_pose())

    def measure(self, wrist: WristPose | None) -> dict[str, float]:
        truth = self.operator.truth
        if wrist is None or not wrist.valid or truth is None:
            return {}
        error = float(np.linalg.norm(wrist.position - truth.position))
        self.wrist_errors.append(error)
        return {"wrist_error_m": error}

    def settings(self) -> dict:
        return {
            "synthetic_operator": self.operator.settings(),
            "operator_model": self.plan.model.to_dict(),
        }
