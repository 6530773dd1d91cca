"""Teleoperation interfaces: what turns an operator into env actions, one step at a time.

    OAT:        HandSource ─HandFrame─▶ TeleopPipeline ─TeleopCommand─▶ action
    keyboard:   one key at a time ─Δpose, gripper toggle─▶ DeltaController ─▶ action
    SpaceMouse: 6-D velocity      ─Δpose, gripper toggle─▶ DeltaController ─▶ action

Each interface has `reset(env, obs)` and `act(obs) -> Step`. The simulated operators
(`SimKeyboard`, `SimSpaceMouse`, the synthetic OAT operator) all follow the same scripted task
plan (the env's expert), so differences in completion time come from the interface alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from oat_envs.action import ActionLayout
from oat_teleop.types import HandFrame, WristPose

# robosuite's keyboard/SpaceMouse semantics expressed per 30 Hz control step.
KEY_POS_STEP = 0.005  # m per step while a translation key is held (0.15 m/s)
KEY_ROT_STEP = 0.02  # rad per step while a rotation key is held (0.6 rad/s)
SPACEMOUSE_MAX_VEL = 0.25  # m/s at full deflection
SPACEMOUSE_MAX_ANG_VEL = 1.2  # rad/s at full deflection


class StreamEnded(RuntimeError):
    """Raised by `act` when the hand source has no more frames (a camera was lost, a video or
    replay ended): the episode loop ends the episode on it."""


@dataclass
class Step:
    """One interface step: the action plus the human signal that produced it (if any)."""

    action: NDArray
    frame: HandFrame | None = None
    wrist: WristPose | None = None
    engaged: bool = True
    info: dict = field(default_factory=dict)


class Interface(Protocol):
    """What the episode loop drives (`collect.loop.run_episode`).

    Attributes:
        name: "oat" | "keyboard" | "spacemouse" (saved in the dataset's settings).
        operated_by_person: a person is at the controls (a live camera, a real keyboard or
            SpaceMouse): the loop runs in real time and the person engages the clutch; false
            for the simulated operators and recordings.
    """

    name: str
    operated_by_person: bool

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        """A new episode of `env` (after `env.reset`)."""

    def act(self, obs: dict) -> Step:
        """The next step; raises StreamEnded when the source has no more frames."""


@dataclass
class DeltaCommand:
    """One device reading: a translation/rotation delta for this step and a gripper toggle."""

    dpos: NDArray  # (3,) m, robot base frame
    drot: NDArray  # (3,) rad, rotation vector in the robot base frame
    toggle_gripper: bool = False


class DeltaDevice(Protocol):
    operated_by_person: bool  # a physical device in a person's hand (not an operator model)

    def reset(self, env: Any, obs: dict) -> None: ...

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand: ...


class DeltaController:
    """robosuite-style delta end-effector control: integrates device deltas into a wrist target."""

    def __init__(self, name: str, device: DeltaDevice, layout: ActionLayout) -> None:
        self.name = name
        self.device = device
        self.operated_by_person = bool(device.operated_by_person)
        self.layout = layout
        self.closed = False
        self.pos = np.zeros(3)
        self.rot = np.eye(3)
        self.hand_open = np.asarray(layout.hand_low, float)
        self.hand_closed = np.asarray(layout.hand_high, float)

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        # The gripper key toggles between the robot's open hand and its grasp (for a dexterous
        # hand a binary grasp posture, as a keyboard or SpaceMouse button can only toggle).
        grasp = env.unwrapped.robot.grasp
        self.hand_open = np.asarray(grasp.open_ctrl, float)
        self.hand_closed = np.asarray(grasp.close_ctrl, float)
        self.pos, self.rot = (np.array(x, float) for x in env.unwrapped.ee_pose())
        self.closed = False
        self.device.reset(env, obs)

    def act(self, obs: dict) -> Step:
        cmd = self.device.read(obs, self.pos, self.rot)
        self.pos = self.pos + np.asarray(cmd.dpos, float)
        if np.any(cmd.drot):
            self.rot = SO3.exp(np.asarray(cmd.drot, float)).as_matrix() @ self.rot
        if cmd.toggle_gripper:
            self.closed = not self.closed
        hand = self.hand_closed if self.closed else self.hand_open
        return Step(
            self.layout.pack(self.pos, self.rot, hand), info={"gripper_closed": self.closed}
        )

    def settings(self) -> dict:
        """What goes into oat_settings.json: the interface and its device's parameters."""
        device = getattr(self.device, "settings", None)
        return {
            "interface": self.name,
            "device": device() if device else type(self.device).__name__,
        }

    def close(self) -> None:
        close = getattr(self.device, "close", None)
        if close is not None:
            close()


# ---------------------------------------------------------------- simulated operators (models)


def _rotvec_error(target: NDArray, current: NDArray) -> NDArray:
    """Rotation vector taking `current` to `target`, in the base frame."""
    return SO3.from_matrix(target @ current.T).log()


class ExpertPlan:
    """The shared task plan: the scripted expert's intended wrist pose and grasp state."""

    def __init__(self) -> None:
        self.expert = None
        self.layout: ActionLayout | None = None
        self.closure = 0.0

    def reset(self, env: Any) -> None:
        from oat_envs import make_expert

        self.expert = make_expert(env)
        self.layout = env.unwrapped.layout
        grasp = env.unwrapped.robot.grasp
        self._open = np.asarray(grasp.open_ctrl, float)
        self._span = np.asarray(grasp.close_ctrl, float) - self._open

    def intent(self, obs: dict) -> tuple[NDArray, NDArray, bool]:
        """(wrist position, wrist rotation, grasp wanted); `closure` in [0, 1] is the plan's hand
        command projected on the robot's open -> grasp direction."""
        assert self.expert is not None and self.layout is not None
        pos, rot, hand = self.layout.unpack(self.expert(obs))
        c = float((hand - self._open) @ self._span / max(self._span @ self._span, 1e-12))
        self.closure = float(np.clip(c, 0.0, 1.0))
        return pos, rot, self.closure > 0.5


class SimKeyboard:
    """A keyboard operator model: one key held at a time, robosuite's fixed step sizes.

    Each step it presses the key that most reduces the largest remaining error (translation
    axes in metres compared with rotation axes in radians x 0.1 m/rad); it toggles the gripper
    (one key press, which costs that step) when the plan's grasp state changes.
    """

    operated_by_person = False

    def __init__(self, pos_tol: float = 0.002, rot_tol: float = 0.03) -> None:
        self.plan = ExpertPlan()
        self.pos_tol, self.rot_tol = pos_tol, rot_tol
        self.closed = False

    def reset(self, env: Any, obs: dict) -> None:
        self.plan.reset(env)
        self.closed = False

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        pos, rot, want_closed = self.plan.intent(obs)
        zero = np.zeros(3)
        if want_closed != self.closed:
            self.closed = want_closed
            return DeltaCommand(zero, zero, toggle_gripper=True)
        dp = pos - target_pos
        dr = _rotvec_error(rot, target_rot)
        scores = np.concatenate([np.abs(dp) / KEY_POS_STEP, np.abs(dr) / KEY_ROT_STEP])
        active = np.concatenate([np.abs(dp) > self.pos_tol, np.abs(dr) > self.rot_tol])
        if not active.any():
            return DeltaCommand(zero, zero)
        k = int(np.argmax(np.where(active, scores, -1.0)))
        dpos, drot = np.zeros(3), np.zeros(3)
        if k < 3:
            dpos[k] = np.sign(dp[k]) * min(KEY_POS_STEP, abs(dp[k]))
        else:
            drot[k - 3] = np.sign(dr[k - 3]) * min(KEY_ROT_STEP, abs(dr[k - 3]))
        return DeltaCommand(dpos, drot)


class SimSpaceMouse:
    """A SpaceMouse operator model: a proportional 6-D velocity, saturated at the device's range."""

    operated_by_person = False

    def __init__(self, dt: float = 1 / 30, gain: float = 4.0) -> None:
        self.plan = ExpertPlan()
        self.dt, self.gain = dt, gain
        self.closed = False

    def reset(self, env: Any, obs: dict) -> None:
        self.plan.reset(env)
        self.dt = env.unwrapped.control_dt
        self.closed = False

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        pos, rot, want_closed = self.plan.intent(obs)
        toggle = want_closed != self.closed
        self.closed = want_closed
        v = self.gain * (pos - target_pos)
        w = self.gain * _rotvec_error(rot, target_rot)
        v *= min(1.0, SPACEMOUSE_MAX_VEL / max(np.linalg.norm(v), 1e-12))
        w *= min(1.0, SPACEMOUSE_MAX_ANG_VEL / max(np.linalg.norm(w), 1e-12))
        return DeltaCommand(v * self.dt, w * self.dt, toggle_gripper=toggle)
