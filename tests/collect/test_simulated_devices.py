"""`collect --interface keyboard|spacemouse --source synthetic`: demonstrations from the operator
model of `collect bench` on the simulated device, recorded the way a user records them.

Checked against references outside the recorder: the env itself (the recorded actions, replayed
from the logged seed in a fresh `oat_envs/Stack-v0`, solve the task), and the device's own
definition (robosuite's held-key semantics: the keyboard moves one axis by one key step per
frame; the SpaceMouse's per-axis speed bound).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from collect.distributed import person_operated
from collect.interfaces import KEY_POS_STEP, SPACEMOUSE_MAX_VEL

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def _record(interface: str, root: Path) -> list[dict]:
    cmd = [sys.executable, "-m", "collect", "--task", "stack", "--interface", interface]
    cmd += ["--source", "synthetic", "--episodes", "1", "--max-attempts", "2"]
    cmd += ["--cameras", "front", "--camera-size", "32x32", "--root", str(root)]
    cmd += ["--view", "none", "--quiet"]
    r = subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = (root / "oat_episodes.jsonl").read_text().splitlines()
    return [json.loads(line) for line in rows if line.strip()]


def _actions(root: Path) -> np.ndarray:
    import pandas as pd

    files = sorted((root / "data").rglob("*.parquet"))
    table = pd.concat([pd.read_parquet(f) for f in files]).reset_index(drop=True)
    return np.stack(table["action"].to_numpy())


def _replay_succeeds(actions: np.ndarray, seed: int) -> bool:
    env = gym.make("oat_envs/Stack-v0")
    try:
        env.reset(seed=seed)
        success = False
        for a in actions:
            _, _, term, trunc, info = env.step(a)
            success = bool(info["is_success"])
            if term or trunc:
                break
        return success
    finally:
        env.close()


@pytest.mark.parametrize("interface", ["keyboard", "spacemouse"])
def test_simulated_device_demos_solve_the_task_with_the_devices_motions(interface, tmp_path):
    root = tmp_path / interface
    rows = _record(interface, root)
    kept = [r for r in rows if r["kept"]]
    assert len(kept) == 1 and kept[0]["success"]
    actions = _actions(root)
    assert len(actions) == kept[0]["frames"]
    # the env, not the recorder, says the demonstration solves the task
    assert _replay_succeeds(actions, kept[0]["seed"])
    step = np.abs(np.diff(actions[:, :3], axis=0))
    moved = step > 1e-7
    if interface == "keyboard":  # one key held at a time: one axis, one key step
        assert moved.sum(axis=1).max() == 1
        np.testing.assert_allclose(step[moved], KEY_POS_STEP, rtol=1e-4)
    else:  # a 6-DoF puck: several axes at once, each within the device's speed bound
        assert moved.sum(axis=1).max() > 1
        assert step.max() <= SPACEMOUSE_MAX_VEL / 30.0 * (1 + 1e-4)
    # a gripper button only toggles: the hand is either open or closed, never in between
    assert len(np.unique(actions[:, 9:], axis=0)) == 2


def test_only_a_device_in_a_persons_hand_counts_as_person_operated():
    import argparse

    def args(interface: str, source: str = "auto") -> argparse.Namespace:
        return argparse.Namespace(interface=interface, source=source)

    assert person_operated(args("keyboard")) and person_operated(args("spacemouse"))
    assert not person_operated(args("keyboard", "synthetic"))
    assert not person_operated(args("spacemouse", "synthetic"))
    assert not person_operated(args("expert"))  # this raised KeyError before
