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
KEYBOARD_HELP = (
    "keyboard: w/s ±x  a/d ±y  r/f ±z  z/x roll  t/g pitch  c/v yaw  space gripper | "
    "enter save  backspace discard  n reset  q quit"
)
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


class KeyboardDevice:
    """Held keys -> a fixed-size delta per step (robosuite semantics); needs the live view."""

    def __init__(self, view: Any) -> None:
        if view is None or not getattr(view, "has_window", False):
            raise RuntimeError(
                "--interface keyboard needs a display for its key window (none found: is "
                "DISPLAY set?). Without one, benchmark it with the simulated keyboard operator "
                "(`collect bench --interfaces keyboard`)."
            )
        self.view = view

    def reset(self, env: Any, obs: dict) -> None:
        self.view.take_key_presses()

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        d = np.zeros(6)
        for key in self.view.held_keys():
            if key in _KEY_AXES:
                axis, sign = _KEY_AXES[key]
                d[axis] += sign * (KEY_POS_STEP if axis < 3 else KEY_ROT_STEP)
        toggle = "space" in self.view.take_key_presses(("space",))
        return DeltaCommand(d[:3], d[3:], toggle_gripper=toggle)


class SpaceMouseDevice:
    """A SpaceMouse: deflection in [-1, 1]^6 -> a saturated velocity; button 0 toggles the
    gripper."""

    def __init__(self, dt: float = 1 / 30) -> None:
        try:
            import pyspacemouse  # type: ignore[import-not-found]
        except ImportError as e:
            raise RuntimeError(
                "--interface spacemouse needs the `pyspacemouse` driver: "
                "`uv sync --extra devices` (it also needs the system hidapi library)."
            ) from e
        try:
            opened = pyspacemouse.open()
        except Exception as e:  # the driver raises various OSErrors without a device
            raise RuntimeError(f"could not open a SpaceMouse ({e}); is one plugged in?") from e
        if not opened:
            raise RuntimeError("no SpaceMouse found: plug one in (and check udev permissions)")
        self._sm = pyspacemouse
        self.dt = dt
        self._button_was = False

    def reset(self, env: Any, obs: dict) -> None:
        self.dt = env.unwrapped.control_dt

    def read(self, obs: dict, target_pos: NDArray, target_rot: NDArray) -> DeltaCommand:
        s = self._sm.read()
        v = np.array([s.y, -s.x, s.z]) * SPACEMOUSE_MAX_VEL
        w = np.array([-s.roll, -s.pitch, -s.yaw]) * SPACEMOUSE_MAX_ANG_VEL
        pressed = bool(s.buttons and s.buttons[0])
        toggle = pressed and not self._button_was
        self._button_was = pressed
        return DeltaCommand(v * self.dt, w * self.dt, toggle_gripper=toggle)
