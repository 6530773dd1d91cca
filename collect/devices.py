"""Physical input devices for the delta interfaces: a keyboard (through the live view's pygame
window) and a 3Dconnexion SpaceMouse (through the maintained `pyspacemouse` driver)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from collect.interfaces import (
    KEY_POS_STEP,
    KEY_ROT_STEP,
    SPACEMOUSE_MAX_ANG_VEL,
    SPACEMOUSE_MAX_VEL,
    DeltaCommand,
)

# robosuite's keyboard layout: w/s x, a/d y, r/f z; z/x roll, t/g pitch, c/v yaw; space gripper.
_KEY_AXES = {
    "w": (0, -1.0),
    "s": (0, 1.0),
    "a": (1, -1.0),
    "d": (1, 1.0),
    "r": (2, 1.0),
    "f": (2, -1.0),
    "z": (3, 1.0),
    "x": (3, -1.0),
    "t": (4, 1.0),
    "g": (4, -1.0),
    "c": (5, 1.0),
    "v": (5, -1.0),
}


MOTION_KEYS = tuple(_KEY_AXES)
GRIPPER_KEY = "space"
SPACEMOUSE_MAX_REPORTS = 64  # HID reports drained per control step (the device sends ~100/s)


class KeyboardDevice:
    """Held keys -> a fixed-size delta per step (robosuite semantics); needs the live view.

    No press is lost: a key tapped between two reads (say while the loop was inside env.step)
    moves one step per press, a held key one step per read, and every `space` press toggles
    the gripper (two presses between reads cancel, as they would on a real gripper button).
    """

    operated_by_person = True
    #: the live view's key line for this device
    key_help = "w/s a/d r/f move  z/x t/g c/v rotate  space gripper"

    def __init__(self, view: Any) -> None:
        if view is None or not getattr(view, "has_window", False):
            raise RuntimeError(
                "--interface keyboard needs a display for its key window (none found: is "
                "DISPLAY set?). Without one, benchmark it with the simulated keyboard operator "
                "(`collect bench --interfaces keyboard`)."
            )
        self.view = view

    def reset(self, env: Any, obs: dict) -> None:
        pass  # presses made before the episode starts still count: none is dropped

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        held = self.view.held_keys(MOTION_KEYS)
        presses = self.view.count_key_presses((*MOTION_KEYS, GRIPPER_KEY))
        d = np.zeros(6)
        for key, (axis, sign) in _KEY_AXES.items():
            n = max(int(key in held), presses[key])
            d[axis] += n * sign * (KEY_POS_STEP if axis < 3 else KEY_ROT_STEP)
        return DeltaCommand(d[:3], d[3:], toggle_gripper=presses[GRIPPER_KEY] % 2 == 1)

    def settings(self) -> dict:
        return {"device": "keyboard", "pos_step_m": KEY_POS_STEP, "rot_step_rad": KEY_ROT_STEP}


class SpaceMouseDevice:
    """A SpaceMouse through `pyspacemouse` (>= 2): deflection in [-1, 1]^6 -> a saturated
    velocity; button 0 toggles the gripper.

    Axes in the driver's ROS convention (x away from the operator, y left, z up) map onto the
    robot base as the keyboard does (push away = `w` = -x, left = `a` = -y, up = `r` = +z;
    the rotations about the same axes). Every HID report that arrived since the last step is
    read, and every button press counts, so a short press during env.step is not lost.
    """

    operated_by_person = True

    key_help = "push/twist the cap to move  button 0 gripper"

    def __init__(self, dt: float = 1 / 30) -> None:
        try:
            import pyspacemouse  # type: ignore[import-not-found]
        except (ImportError, OSError) as e:  # OSError: easyhid finds no libhidapi
            raise RuntimeError(
                "--interface spacemouse needs the `pyspacemouse` driver and the hidapi library: "
                f"`uv sync --extra devices` and `apt-get install libhidapi-hidraw0` ({e})"
            ) from e
        self._presses = 0
        self._button_was = False
        try:
            self._dev = pyspacemouse.open(
                button_callback=self._on_buttons,
                axis_convention=pyspacemouse.AxisConvention.ROS,
            )
        except Exception as e:  # the driver raises RuntimeError/OSError without a device
            raise RuntimeError(
                f"could not open a SpaceMouse ({e}): plug one in (and check the udev "
                "permissions of /dev/hidraw*)"
            ) from e
        self.dt = dt

    def _on_buttons(self, state: Any, buttons: list[int]) -> None:
        pressed = bool(buttons and buttons[0])
        self._presses += pressed and not self._button_was
        self._button_was = pressed

    def reset(self, env: Any, obs: dict) -> None:
        self.dt = env.unwrapped.control_dt

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        s = self._dev.read()
        for _ in range(SPACEMOUSE_MAX_REPORTS):  # drain: the latest deflection, every press
            t = s.t
            s = self._dev.read()
            if s.t == t:
                break
        v = np.array([-s.x, -s.y, s.z]) * SPACEMOUSE_MAX_VEL
        w = np.array([-s.roll, -s.pitch, s.yaw]) * SPACEMOUSE_MAX_ANG_VEL
        toggle, self._presses = self._presses % 2 == 1, 0
        return DeltaCommand(v * self.dt, w * self.dt, toggle_gripper=toggle)

    def settings(self) -> dict:
        return {
            "device": "spacemouse",
            "name": self._dev.name,
            "max_vel_m_s": SPACEMOUSE_MAX_VEL,
            "max_ang_vel_rad_s": SPACEMOUSE_MAX_ANG_VEL,
        }

    def close(self) -> None:
        self._dev.close()
