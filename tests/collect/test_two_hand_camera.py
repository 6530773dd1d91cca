"""`collect --task handover --source video:PATH`: both hands of one camera image, through
real MediaPipe, each to its own arm. The video is built from the real hand video: each frame
beside its mirror image, so the left half shows the operator's right hand and the right half
an exact mirror of it, a left hand. What each arm must then get is known by construction."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}
FRAMES = 75  # 2.5 s of the real video, from frame 200 (the hand moves across and closer)
W, H = 1280, 360  # two 640x360 halves


def _collect(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", *args]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def two_hand_video(human_hand_video: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("two_hand_video") / "both_hands.mp4"
    cap = cv2.VideoCapture(str(human_hand_video))
    cap.set(cv2.CAP_PROP_POS_FRAMES, 200)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), 30, (W, H))
    for _ in range(FRAMES):
        ok, frame = cap.read()
        assert ok
        half = cv2.resize(frame, (W // 2, H), interpolation=cv2.INTER_AREA)
        writer.write(np.hstack([half, half[:, ::-1]]))
    writer.release()
    cap.release()
    return out


def test_a_video_of_both_hands_drives_each_arm_with_its_own_hand(two_hand_video, tmp_path):
    root = tmp_path / "handover"
    r = _collect(
        "--task", "handover", "--source", f"video:{two_hand_video}", "--episodes", "1",
        "--max-attempts", "1", "--keep-failed", "--cameras", "front", "--camera-size", "48x64",
        "--root", str(root),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    assert "the hand source ended" in r.stderr  # the episode ran to the end of the file
    df = pd.concat(pd.read_parquet(f) for f in sorted(root.glob("data/*/*.parquet")))
    assert len(df) == FRAMES  # one recorded step per video frame
    col = {
        k: np.stack(df[k].to_numpy()).reshape(len(df), -1)
        for k in df.columns
        if k.startswith(("human.", "action"))
    }
    valid = (col["human.arm0.valid"][:, 0] > 0) & (col["human.arm1.valid"][:, 0] > 0)
    assert valid.mean() >= 0.9, valid.mean()
    l0 = col["human.arm0.landmarks_2d"].reshape(-1, 21, 2)[valid]
    l1 = col["human.arm1.landmarks_2d"].reshape(-1, 21, 2)[valid]
    # arm0 is driven by the operator's right hand: the unmirrored one, in the left half
    assert np.all(l0[:, :, 0] < W / 2) and np.all(l1[:, :, 0] > W / 2)
    # and arm1's hand is its mirror image (MediaPipe on the mirrored pixels: ~1 px)
    assert np.median(np.abs(l1[..., 0] + l0[..., 0] - W)) < 3.0
    assert np.median(np.abs(l1[..., 1] - l0[..., 1])) < 3.0
    # Each arm follows its hand; the mirror hand moves the other arm mirrored across the
    # arms' plane of symmetry (world y; the two bases face the same way): the same x and z
    # motion, the opposite y motion.
    names = json.loads((root / "meta" / "info.json").read_text())["features"]["action"]
    i0, i1 = names["names"].index("arm0.wrist_x"), names["names"].index("arm1.wrist_x")
    a = col["action"]
    d0, d1 = a[:, i0 : i0 + 3] - a[0, i0 : i0 + 3], a[:, i1 : i1 + 3] - a[0, i1 : i1 + 3]
    assert np.ptp(d0, axis=0).max() > 0.05 and np.ptp(d1, axis=0).max() > 0.05  # both move
    corr = [np.corrcoef(d0[:, k], d1[:, k])[0, 1] for k in range(3)]
    assert corr[0] > 0.8 and corr[1] < -0.8 and corr[2] > 0.8, corr
    settings = json.loads((root / "oat_settings.json").read_text())
    assert settings["sessions"][-1]["hands"] == {"arm0": "right", "arm1": "left"}


def test_a_two_arm_task_refuses_a_one_hand_replay_in_one_line(tmp_path):
    r = _collect("--task", "handover", "--source", f"replay:{tmp_path / 'x.jsonl'}", timeout=300)
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("collect: error: --task handover has two arms: --source replay:")
    assert "webcam" in last and "synthetic" in last


def test_a_person_starts_with_the_clutch_open_and_space_engages_both_hands(two_hand_video):
    """A person at a webcam (`operated_by_person`): while the master clutch is open neither
    arm follows its hand and the command stays where the arms are; after the clutch key both
    hands engage and both arms move."""
    import argparse

    from collect.session import make_env
    from collect.two_hand_interface import open_two_hand_camera

    env = make_env("handover", "bimanual_ur5e_2f85", ("front",), (48, 64), obs_type="state")
    args = argparse.Namespace(
        source=f"video:{two_hand_video}", intrinsics=None, hand_model="full", mirrored=False,
        detector_thread=False, camera_placement="below", scale=2.5,
    )  # fmt: skip
    iface = open_two_hand_camera(args, env)
    iface.operated_by_person = True  # as a webcam declares it (a video does not)
    try:
        obs, _ = env.reset(seed=0)
        iface.reset(env, obs)
        u = env.unwrapped
        start = [u.ee_pose(i)[0].copy() for i in range(2)]
        held = []
        for _ in range(10):  # clutch open: hands seen, arms hold
            step = iface.act(obs)
            assert len(step.hands) == 2 and all(h.frame is not None for h in step.hands)
            assert not any(h.engaged for h in step.hands)
            held.append([cmd[0] for cmd in u.layout.unpack_arms(step.action)])
            obs, *_ = env.step(step.action)
        for targets in held:
            for arm, target in enumerate(targets):
                assert np.linalg.norm(target - start[arm]) < 0.01  # within 1 cm of the arm
        iface.toggle_clutch()  # the person presses space
        moved = [[], []]
        for _ in range(30):
            step = iface.act(obs)
            assert all(h.engaged for h in step.hands)
            for arm, cmd in enumerate(u.layout.unpack_arms(step.action)):
                moved[arm].append(cmd[0])
            obs, *_ = env.step(step.action)
        for arm in range(2):
            assert np.ptp(np.array(moved[arm]), axis=0).max() > 0.03  # both arms follow
        # The person opens arm0's own clutch (key 1): arm0 holds exactly, arm1 goes on.
        iface.toggle_arm_clutch(0)
        held0, moving1 = [], []
        for _ in range(20):
            step = iface.act(obs)
            assert not step.hands[0].engaged and step.hands[1].engaged
            cmds = u.layout.unpack_arms(step.action)
            held0.append(cmds[0][0])
            moving1.append(cmds[1][0])
            obs, *_ = env.step(step.action)
        assert np.ptp(np.array(held0), axis=0).max() == 0.0
        assert np.ptp(np.array(moving1), axis=0).max() > 0.01
        iface.toggle_arm_clutch(0)  # closed again: arm0 re-anchors where its hand is
        back = []
        for _ in range(10):
            step = iface.act(obs)
            back.append(u.layout.unpack_arms(step.action)[0][0])
            obs, *_ = env.step(step.action)
        assert step.hands[0].engaged
        assert np.linalg.norm(back[0] - held0[-1]) < 0.01  # no jump on re-engaging
        with pytest.raises(ValueError, match="out of range"):
            iface.toggle_arm_clutch(2)
    finally:
        iface.close()
        env.close()
