"""The SpaceMouse interface through the real driver (pyspacemouse -> easyhid): the only fake is
the HID device itself (enumeration and its read of raw USB HID reports), where no hardware
exists. Expected motion follows from the HID usage tables (x right, y toward the user, z down;
a SpaceNavigator reports int16 axes, 350 = full deflection) and the documented mapping."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hid_fake import FULL, report
from mink.lie import SO3

from collect.__main__ import main as collect_main
from collect.interfaces import SPACEMOUSE_MAX_ANG_VEL, SPACEMOUSE_MAX_VEL, DeltaController
from collect.session import make_env


@pytest.fixture
def env():
    e = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    yield e
    e.close()


def _controller(env):
    from collect.devices import SpaceMouseDevice

    obs, _ = env.reset(seed=0)
    ctrl = DeltaController("spacemouse", SpaceMouseDevice(), env.unwrapped.layout)
    ctrl.reset(env, obs)
    return ctrl, obs


def test_deflections_move_the_target_along_the_documented_base_axes(hid, env):
    ctrl, obs = _controller(env)
    dt = env.unwrapped.control_dt
    cases = [  # raw report -> expected (dpos, drot) per step in the robot base frame
        (report(1, 0, -FULL, 0), [-1, 0, 0], [0, 0, 0]),  # push away: -x (as `w`)
        (report(1, -FULL, 0, 0), [0, -1, 0], [0, 0, 0]),  # left: -y (as `a`)
        (report(1, 0, 0, -FULL), [0, 0, 1], [0, 0, 0]),  # lift: +z (as `r`)
        (report(1, 0, 0, 0), [0, 0, 0], [0, 0, 0]),  # released
        (report(2, 0, 0, -FULL // 2), [0, 0, 0], [0, 0, 0.5]),  # twist ccw from above: +yaw
    ]
    for rep, dpos, drot in cases:
        pos, rot = ctrl.pos.copy(), ctrl.rot.copy()
        hid.reports.append(rep)
        ctrl.act(obs)
        np.testing.assert_allclose(ctrl.pos - pos, np.array(dpos) * SPACEMOUSE_MAX_VEL * dt)
        got = SO3.from_matrix(ctrl.rot @ rot.T).log()
        np.testing.assert_allclose(got, np.array(drot) * SPACEMOUSE_MAX_ANG_VEL * dt, atol=1e-9)
        hid.reports.append(report(2))  # centre the rotation again
        ctrl.act(obs)


def test_every_report_since_the_last_step_is_read_and_a_short_press_is_not_lost(hid, env):
    ctrl, obs = _controller(env)
    dt = env.unwrapped.control_dt
    # Ten reports arrive during one env.step: the latest deflection counts, not the first.
    hid.reports += [report(1, 0, -FULL + 10 * k, 0) for k in range(9)] + [report(1, FULL, 0, 0)]
    pos = ctrl.pos.copy()
    ctrl.act(obs)
    assert not hid.reports
    np.testing.assert_allclose(ctrl.pos - pos, [0, SPACEMOUSE_MAX_VEL * dt, 0])
    # Button 0 pressed and released within one step: the gripper toggles once, then stays.
    hid.reports += [report(1), report(3, 1), report(3, 0)]
    assert ctrl.act(obs).info["gripper_closed"]
    assert ctrl.act(obs).info["gripper_closed"]
    hid.reports += [report(3, 1)]  # held across steps: one toggle
    assert not ctrl.act(obs).info["gripper_closed"]
    assert not ctrl.act(obs).info["gripper_closed"]


def test_no_spacemouse_is_a_clear_error(monkeypatch, env):
    import pyspacemouse.api

    from collect.devices import SpaceMouseDevice

    class Empty:
        def find(self, **_: object) -> list:
            return []

    monkeypatch.setattr(pyspacemouse.api, "Enumeration", Empty)
    with pytest.raises(RuntimeError, match="could not open a SpaceMouse.*plug one in"):
        SpaceMouseDevice()


def test_collect_interface_spacemouse_starts_and_records(hid, tmp_path: Path):
    root = tmp_path / "sm"
    argv = ["--interface", "spacemouse", "--task", "pick-place", "--episodes", "1"]
    argv += ["--max-attempts", "1", "--keep-failed", "--root", str(root), "--view", "none"]
    argv += ["--no-realtime", "--quiet", "--cameras", "front", "--camera-size", "48x64"]
    hid.reports += [report(1, 0, 0, -FULL // 4)]  # lift a little, then hold
    assert collect_main(argv) == 0
    settings = json.loads((root / "oat_settings.json").read_text())["sessions"][-1]
    assert settings["interface"] == "spacemouse"
    assert settings["device"]["name"] == "SpaceNavigator"
    episodes = [json.loads(x) for x in (root / "oat_episodes.jsonl").read_text().splitlines()]
    assert [(e["kept"], e["reason"]) for e in episodes] == [(True, "time limit")]
    assert not hid.opened  # released at the end
