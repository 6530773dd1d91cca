"""`collect bench --operator human`: the person's live view is passed to the devices, the trial
reads their keys in a real window (xdotool on Xvfb), for the keyboard, OAT (a replay standing in
for the camera, the clutch on `space`) and the SpaceMouse (the real driver, only the HID device
faked); the bench writes the same JSON rows for a person; without a display it says so."""

from __future__ import annotations

import threading
import time

import numpy as np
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


def _clutch_replay(tmp_path):
    """A still hand for 1.5 s, then a 2 cm move along camera x, then still (3.5 s at 30 Hz)."""
    from hand_script import HOME, path_through, write_replay

    wrists = path_through([(HOME, 1, 44), (HOME + D, 20, 40)])
    assert len(wrists) == N_FRAMES
    return write_replay(tmp_path / "hand.jsonl", wrists)


D = np.array([0.02, 0.0, 0.0])
N_FRAMES = 105
# base_R_camera of the camera below the hand (see test_oat_clutch.py): camera x = base +y
BELOW = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def test_human_oat_trial_engages_the_clutch_on_space_only(display, xdo, monkeypatch, tmp_path):
    """A person's OAT trial (a replay standing in for the camera): without a key the robot
    holds; with `space` (a real X event) before the hand moves it follows the hand."""
    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    replay = _clutch_replay(tmp_path)
    view = LiveView(title="bench")
    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        env.reset(seed=0)
        ee0 = env.unwrapped.ee_pose()[0]
        xdo("windowfocus", "--sync", first_window(xdo))
        moved = []
        for key in (None, "space"):
            iface = make_interface("oat", "human", env, view, source=f"replay:{replay}")
            assert not iface.auto_engage  # the person's clutch, even on a replay
            timer = threading.Timer(0.5, xdo, ("key", key)) if key else None
            if timer:
                timer.start()
            ok, t = run_trial(env, iface, seed=0, view=view)  # ends with the replay
            if timer:
                timer.join()
            assert not ok and t == pytest.approx(N_FRAMES / 30)
            cmd = iface.pipeline.last_command
            assert cmd.engaged == (key == "space")
            moved.append(cmd.wrist_position - ee0)
            iface.close()
        np.testing.assert_allclose(moved[0], 0.0, atol=1e-9)  # held where it started
        np.testing.assert_allclose(moved[1], 2.5 * BELOW @ D, atol=3e-3)  # followed the hand
    finally:
        env.close()
        view.close()


def test_human_spacemouse_trial_reads_the_device_in_real_time(display, xdo, monkeypatch, hid):
    """A person's SpaceMouse trial through the real driver (only the HID device faked): a lift
    at half deflection moves the target up at half the full-scale speed, paced in real time,
    and a button press toggles the gripper; `q` in the window stops it."""
    from hid_fake import FULL, report

    from collect.interfaces import SPACEMOUSE_MAX_VEL
    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    view = LiveView(title="bench")
    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        iface = make_interface("spacemouse", "human", env, view)
        dt = env.unwrapped.control_dt
        xdo("windowfocus", "--sync", first_window(xdo))
        hid.reports += [report(1, 0, 0, -FULL // 2), report(3, 1), report(3, 0)]
        timer = threading.Timer(1.5, xdo, ("key", "q"))
        timer.start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt, match="quit from the live view"):
            run_trial(env, iface, seed=0, view=view)
        wall = time.perf_counter() - t0
        timer.join()
        env.reset(seed=0)
        ee0 = env.unwrapped.ee_pose()[0]
        d = iface.pos - ee0
        steps = d[2] / (0.5 * SPACEMOUSE_MAX_VEL * dt)  # one half-speed step per control step
        assert abs(steps - round(steps)) < 1e-6 and 15 <= round(steps) <= wall / dt + 1, steps
        np.testing.assert_allclose(d[:2], 0.0, atol=1e-12)  # straight up
        assert iface.closed  # the button press toggled the gripper once
        iface.close()
    finally:
        env.close()
        view.close()


def test_human_bench_writes_the_same_json_rows(display, monkeypatch, tmp_path):
    """`collect bench --operator human --interfaces oat --source replay:...` end to end: the
    live view opens, the trial runs until the replay ends, and the row has the simulated
    bench's schema, with the person's source and the objects' final poses (the clutch on
    `space` is the test above)."""
    import json

    from collect.bench import ROW_KEYS

    monkeypatch.setenv("DISPLAY", display)
    replay = _clutch_replay(tmp_path)
    out = tmp_path / "human.json"
    argv = ["--operator", "human", "--interfaces", "oat", "--tasks", "pick-place"]
    assert (
        bench_main([*argv, "--source", f"replay:{replay}", "--trials", "1", "--out", str(out)]) == 0
    )
    (row,) = json.loads(out.read_text())
    assert set(ROW_KEYS) <= set(row) and row["operator"] == "human" and row["trials"] == 1
    assert row["source"] == f"replay:{replay}" and row["operator_model"] is None
    assert row["success_rate"] == 0.0 and row["times_s"] == []  # a hand that does no task
    (trial,) = row["trial_results"]
    assert trial["seed"] == 0 and trial["time_s"] == pytest.approx(N_FRAMES / 30)
    assert set(trial["objects"]) == {"object"} and len(trial["objects"]["object"]) == 7
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"
