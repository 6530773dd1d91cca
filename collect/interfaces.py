"""Teleoperation interfaces: what turns an operator into env actions, one step at a time.

    OAT:        HandSource ─HandFrame─▶ TeleopPipeline ─TeleopCommand─▶ action
    expert:     the task's scripted expert (privileged state) ─▶ action, no person in the loop
    keyboard:   one key at a time ─Δpose, gripper toggle─▶ DeltaController ─▶ action
    SpaceMouse: 6-D velocity      ─Δpose, gripper toggle─▶ DeltaController ─▶ action

Each interface has `reset(env, obs)` and `act(obs) -> Step`. The simulated operators that
drive them in `collect bench` are one model of a person, in `collect.operators`.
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
# SpaceMouse full deflection, per axis, in the keyboard's units as robosuite relates them: its
# driver scales a full deflection (1.0 after /350 counts) to 0.005 x 125 = 0.625 of the OSC
# controller's output range where a held key gives 1.0 (0.05 x 75, clipped), and rotation to
# 0.005 x 50 = 0.25 where a rotation key gives 0.1 x 1.5 = 0.15
# (robosuite/devices/spacemouse.py, keyboard.py: _postprocess_device_outputs).
SPACEMOUSE_MAX_VEL = 0.625 * KEY_POS_STEP * 30  # m/s per axis (0.094)
SPACEMOUSE_MAX_ANG_VEL = 0.25 / 0.15 * KEY_ROT_STEP * 30  # rad/s per axis (1.0)


class StreamEnded(RuntimeError):
    """Raised by `act` when the hand source has no more frames (a camera was lost, a video or
    replay ended): the episode loop ends the episode on it."""


@dataclass(frozen=True)
class HandSignal:
    """One arm's human signal in a step of a several-arm interface: the hand frame its
    pipeline got (None: no hand), its wrist estimate and whether that arm's clutch is engaged."""

    frame: HandFrame | None
    wrist: WristPose | None
    engaged: bool


@dataclass
class Step:
    """One interface step: the action plus the human signal that produced it (if any).

    One arm: `frame`, `wrist`, `engaged`. Several arms (`collect.two_hand_interface`): `hands`,
    one `HandSignal` per arm in action order (`frame` / `wrist` stay None; `engaged` is
    whether every arm's clutch is)."""

    action: NDArray
    frame: HandFrame | None = None
    wrist: WristPose | None = None
    engaged: bool = True
    info: dict = field(default_factory=dict)
    hands: tuple[HandSignal, ...] = ()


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


class ExpertInterface:
    """The task's scripted expert driving the env directly (`collect --interface expert`): the
    clean-data control for imitation learning (no detector noise, no operator latency, no
    clutch). Its actions are the expert's absolute commands, the same layout as every other
    interface's; its frames carry no human signal (`human.valid` false)."""

    name = "expert"
    operated_by_person = False

    def __init__(self) -> None:
        self.expert: Any = None

    def reset(self, env: Any, obs: dict, seed: int | None = None) -> None:
        from oat_envs import make_expert

        self.expert = make_expert(env)  # plans from the state at the first act

    def act(self, obs: dict) -> Step:
        return Step(np.asarray(self.expert(obs), dtype=np.float32))

    def settings(self) -> dict:
        return {"interface": self.name, "device": "scripted expert (oat_envs.make_expert)"}
