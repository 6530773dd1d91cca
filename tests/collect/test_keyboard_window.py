"""`collect --interface keyboard` driven the way a person drives it: a real pygame window on an
Xvfb display, real X key events from xdotool (XTEST), every documented key, and a successful
pick-place episode recorded from a key plan computed from the scene at the start of the
episode (the cube's and the bin's poses, which the live view shows the person).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from mink.lie import SO3
from x_display import first_window

from collect.interfaces import KEY_POS_STEP, KEY_ROT_STEP
from collect.session import make_env

SEED = 5  # the seed of the successful (fourth) attempt below (few keys)
AXIS_KEYS = (("w", "s"), ("a", "d"), ("f", "r"))  # (negative, positive) per base axis


def _keys(xdo, keys: list[str], delay_ms: int = 30) -> None:
    if keys:
        xdo("key", "--delay", str(delay_ms), *keys)


def _taps(delta: np.ndarray) -> list[str]:
    """Key taps moving the keyboard's target by `delta` (3,) m, rounded to whole steps."""
    out: list[str] = []
    for axis, d in enumerate(delta):
        n = int(round(d / KEY_POS_STEP))
        out += [AXIS_KEYS[axis][n > 0]] * abs(n)
    return out


def pick_place_plan(seed: int) -> list[tuple[list[str], float]]:
    """[(key taps, seconds to wait after them)] that pick the cube and drop it in the bin.

    From the scene at reset: the ee pose, the cube's position and yaw, the bin's position.
    The keyboard integrates whole steps from the ee pose at reset, so the targets are exact
    up to half a step (2.5 mm, 0.01 rad).
    """
    from oat_envs import make_expert
    from oat_envs.tasks.base import quat_yaw
    from oat_envs.tasks.expert import topdown_rotation

    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    env.reset(seed=seed)
    u = env.unwrapped
    expert = make_expert(env)  # its grasp geometry (tcp offset, grasp frame), not its plan
    p0, r0 = u.ee_pose()
    obj, quat = u.object_pose("object")
    bin_xy = u.task.bin_position(u)[:2]
    env.close()
    yaw = expert.grasp_yaw(quat_yaw(quat), np.pi / 2)
    rotvec = SO3.from_matrix(topdown_rotation(yaw) @ expert.r_grasp_ee @ r0.T).log()
    n_yaw = int(round(rotvec[2] / KEY_ROT_STEP))
    rot = SO3.exp(np.array([0.0, 0.0, n_yaw * KEY_ROT_STEP])).as_matrix() @ r0
    z = max(obj[2], u.robot.grasp.min_tcp_height)

    def ee(x: float, y: float, tz: float) -> np.ndarray:
        return np.array([x, y, tz]) - rot @ expert.tcp_offset

    waypoints = [
        (ee(obj[0], obj[1], z + 0.08), 0.8),  # above the cube
        (ee(obj[0], obj[1], z), 1.0),  # down to it
        ("space", 0.8),  # close
        (ee(obj[0], obj[1], z + 0.10), 0.5),  # lift clear of the bin's walls (7 cm)
        (ee(bin_xy[0], bin_xy[1], z + 0.10), 1.0),  # over the bin
        (ee(bin_xy[0], bin_xy[1], z + 0.06), 0.5),  # lower
        ("space", 3.0),  # open: the cube drops in
    ]
    plan: list[tuple[list[str], float]] = [(["v" if n_yaw < 0 else "c"] * abs(n_yaw), 0.3)]
    target = p0.copy()  # the keyboard's integrated target
    for goal, wait in waypoints:
        if isinstance(goal, str):
            plan.append(([goal], wait))
            continue
        taps = _taps(goal - target)
        for k in taps:
            axis = next(i for i, pair in enumerate(AXIS_KEYS) if k in pair)
            target[axis] += KEY_POS_STEP * (1 if k == AXIS_KEYS[axis][1] else -1)
        plan.append((taps, wait))
    return plan


def _wait_lines(path: Path, n: int, proc: subprocess.Popen, timeout: float = 60) -> list[dict]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None or path.exists(), f"collect exited early ({proc.returncode})"
        lines = path.read_text().splitlines() if path.exists() else []
        if len(lines) >= n:
            return [json.loads(x) for x in lines]
        time.sleep(0.1)
    raise AssertionError(f"{path} did not reach {n} episodes in {timeout} s")


def test_keyboard_in_a_real_window_records_a_successful_episode(display, xdo, tmp_path: Path):
    root = tmp_path / "kb"
    log = root / "oat_episodes.jsonl"
    cmd = [sys.executable, "-m", "collect", "--interface", "keyboard", "--task", "pick-place"]
    cmd += [
        "--episodes",
        "2",
        "--seed",
        str(SEED - 3),
        "--root",
        str(root),
        "--view",
        "window",
        "--quiet",
    ]
    env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "egl"}
    plan = pick_place_plan(SEED)
    errlog = (tmp_path / "collect.err").open("w+")
    proc = subprocess.Popen(cmd, env=env, stderr=errlog, text=True)
    try:
        win = first_window(xdo, proc)
        xdo("windowfocus", "--sync", win)
        _keys(xdo, ["BackSpace"])
        _wait_lines(log, 1, proc, timeout=300)  # the loop starts after the dataset is created
        _keys(xdo, ["n"])
        _wait_lines(log, 2, proc)
        _keys(xdo, ["Return"])
        _wait_lines(log, 3, proc)
        time.sleep(0.5)
        # Every rotation key, each cancelled by its opposite (roll, pitch), then the plan.
        for pair in (["z", "z"], ["x", "x"], ["t", "t"], ["g", "g"]):
            _keys(xdo, pair)
            time.sleep(1.0)
        for keys, wait in plan:
            _keys(xdo, keys)
            time.sleep(wait)
        episodes = _wait_lines(log, 4, proc, timeout=30)
        _keys(xdo, ["q"])  # quit during the fifth attempt: the kept episode stays
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        errlog.seek(0)
        err = errlog.read()
    assert proc.returncode == 1, err  # 1 of --episodes 2 kept, then quit: the documented 1
    reasons = [e["reason"] for e in episodes]
    assert reasons[:3] == ["discarded by operator", "discarded by operator", "saved by operator"]
    assert [e["kept"] for e in episodes[:3]] == [False, False, False], episodes
    assert episodes[3]["reason"] == "success" and episodes[3]["kept"], (episodes, err)
    assert episodes[3]["seed"] == SEED
    assert "interrupted (quit from the live view)" in err

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/kb", root=root)
    assert ds.meta.total_episodes == 1
    frames = ds.hf_dataset.with_format("numpy")[:]
    action, success = np.asarray(frames["action"]), np.asarray(frames["next.success"])
    assert bool(success[-1]) and not bool(success[0])
    # z/x (roll) and t/g (pitch) turned the commanded rotation by two whole steps about the
    # base x and y axes (and back): both rotation vectors occur among the recorded actions.
    c1, c2 = action[:, 3:6], action[:, 6:9]
    rot = np.stack([c1, c2, np.cross(c1, c2)], axis=2)  # (T, 3, 3), columns
    turned = np.array([SO3.from_matrix(r @ rot[0].T).log() for r in rot])  # (T, 3) base frame
    for axis in (0, 1):
        want = np.zeros(3)
        want[axis] = 2 * KEY_ROT_STEP
        gap = np.min(np.linalg.norm(np.abs(turned) - want, axis=1))
        assert gap < 1e-6, f"no roll/pitch of two key steps about base axis {axis}: {gap}"
    # The gripper closed and opened again (space twice): the 2F-85's ctrl went open (0) ->
    # closed (255) -> open, nothing in between and no other toggle.
    hand = action[:, 9]
    runs = hand[np.r_[0, np.flatnonzero(np.diff(hand)) + 1]]  # the value of each constant run
    assert runs.tolist() == [0.0, 255.0, 0.0], runs
    settings = json.loads((root / "oat_settings.json").read_text())["sessions"][-1]
    assert settings["interface"] == "keyboard" and settings["device"]["device"] == "keyboard"
