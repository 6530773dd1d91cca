"""A key pressed while the loop is inside env.step reaches the keyboard device: real X key
events (xdotool) into a real live-view window on Xvfb, sent while the main thread steps."""

from __future__ import annotations

import threading
import time

import numpy as np
from x_display import first_window

from collect.cli import LOOP_KEYS
from collect.interfaces import KEY_POS_STEP, DeltaController
from collect.session import make_env


def test_space_and_motion_taps_pressed_during_env_step_are_not_lost(display, xdo, monkeypatch):
    from collect.devices import KeyboardDevice
    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    view = LiveView(title="keys during step")
    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        obs, _ = env.reset(seed=0)
        ctrl = DeltaController("keyboard", KeyboardDevice(view), env.unwrapped.layout)
        ctrl.reset(env, obs)
        win = first_window(xdo)
        xdo("windowfocus", "--sync", win)
        view.take_key_presses()  # nothing queued before the test
        step = ctrl.act(obs)
        pos0 = ctrl.pos.copy()
        sent = threading.Event()

        def press() -> None:
            xdo("key", "--delay", "20", "space", "w", "w", "w")
            sent.set()

        t = threading.Thread(target=press)
        t.start()
        t0 = time.monotonic()
        while not sent.is_set() or time.monotonic() - t0 < 0.3:  # inside env.step only
            obs, *_ = env.step(step.action)
        t.join()
        # What the collect loop does after env.step: it takes its own keys, then the device reads.
        assert view.take_key_presses(LOOP_KEYS) == []
        ctrl.act(obs)
        assert ctrl.closed, "the space pressed during env.step was lost"
        np.testing.assert_allclose(ctrl.pos - pos0, [-3 * KEY_POS_STEP, 0, 0], atol=1e-12)
        ctrl.act(obs)  # nothing new: no second toggle, no further motion
        assert ctrl.closed
        np.testing.assert_allclose(ctrl.pos - pos0, [-3 * KEY_POS_STEP, 0, 0], atol=1e-12)
    finally:
        env.close()
        view.close()


def test_the_arm_clutch_keys_are_the_names_real_key_presses_get(display, xdo, monkeypatch):
    """`1` and `2` (each arm's clutch in a two-arm `collect`) typed into the live view come
    back under the names the collect loop asks for, and only to that reader."""
    from collect.cli import ARM_CLUTCH_KEYS
    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    view = LiveView(title="arm clutch keys")
    try:
        xdo("windowfocus", "--sync", first_window(xdo))
        view.take_key_presses()
        xdo("key", "--delay", "20", "1", "w", "2")
        time.sleep(0.3)
        assert view.take_key_presses(LOOP_KEYS + ARM_CLUTCH_KEYS) == ["1", "2"]
        assert view.take_key_presses() == ["w"]  # left queued for its own reader
    finally:
        view.close()
