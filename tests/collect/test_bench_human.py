"""`collect bench --operator human`: the person's live view is passed to the devices, the trial
reads their keys in a real window (xdotool on Xvfb), and without a display it says so."""

from __future__ import annotations

import threading
import time

import pytest
from x_display import first_window

from collect.bench import main as bench_main
from collect.bench import make_interface, run_trial
from collect.session import make_env


def test_human_keyboard_trial_runs_in_real_time_and_q_stops_it(display, xdo, monkeypatch):
    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    view = LiveView(title="bench")
    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        iface = make_interface("keyboard", "human", env, view)  # raised without the view before
        assert iface.device.view is view
        xdo("windowfocus", "--sync", first_window(xdo))
        timer = threading.Timer(1.5, xdo, ("key", "q"))
        timer.start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt, match="quit from the live view"):
            run_trial(env, iface, seed=0, view=view)
        timer.join()
        assert time.perf_counter() - t0 >= 1.5  # a trial in real time, stopped by the key
    finally:
        env.close()
        view.close()


def test_human_bench_without_a_display_is_a_clear_error(monkeypatch, tmp_path):
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(var, raising=False)
    argv = ["--operator", "human", "--interfaces", "keyboard", "--tasks", "pick-place"]
    with pytest.raises(SystemExit, match="needs a display for the live view"):
        bench_main([*argv, "--trials", "1", "--out", str(tmp_path / "x.json")])
