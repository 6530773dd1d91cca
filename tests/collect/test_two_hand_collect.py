"""`collect --task handover` end to end: the two-handed synthetic operator through one OAT
pipeline per hand into a LeRobot dataset with both hands' human signal, and that dataset's
policy back in the two-arm env through a real `lerobot-eval`."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}
REPO_ID = "local/oat_handover_bimanual_ur5e_2f85"
#: per episode: 14 s. arm0 picks and carries the bar; arm1's hand rests out of view while it
#: does (`SyntheticTwoHands.rest_out_of_view`) and comes in at ~8-10 s to reach for the bar
STEPS = 420
SCALE = 2.5  # collect's default --scale (robot metres per hand metre)


def _collect(*args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", *args]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def handover_dataset(tmp_path_factory) -> Path:
    """Two episodes of STEPS steps, kept whatever their outcome (a handover takes ~25 s)."""
    root = tmp_path_factory.mktemp("two_hands") / "handover"
    r = _collect(
        "--task", "handover", "--source", "synthetic", "--episodes", "2", "--max-attempts", "2",
        "--keep-failed", "--max-steps", str(STEPS), "--cameras", "front",
        "--camera-size", "48x64", "--root", str(root),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    return root


def _columns(root: Path) -> dict[str, np.ndarray]:
    ds = LeRobotDataset(REPO_ID, root=root, video_backend="pyav")
    h = ds.hf_dataset.with_format("numpy")
    return {k: np.asarray(h[k]) for k in ds.meta.features if not k.startswith("observation.im")}


@pytest.mark.xdist_group("handover_dataset")
def test_two_hand_dataset_has_per_arm_human_features(handover_dataset: Path):
    import oat_envs

    ds = LeRobotDataset(REPO_ID, root=handover_dataset, video_backend="pyav")
    assert ds.num_episodes == 2 and len(ds) == 2 * STEPS
    assert ds.meta.robot_type == "bimanual_ur5e_2f85"
    f = ds.meta.features
    per_hand = {"landmarks_2d": (42,), "landmarks_3d": (63,), "wrist_pose": (9,)}
    flags = {"valid": (1,), "engaged": (1,)}
    human = {f"human.{a}.{k}": s for a in ("arm0", "arm1") for k, s in (per_hand | flags).items()}
    base = {
        "observation.state", "observation.environment_state", "observation.images.front",
        "action", "next.reward", "next.done", "next.success",
    }  # fmt: skip
    defaults = {"timestamp", "frame_index", "episode_index", "index", "task_index"}
    assert set(f) == base | set(human) | defaults  # no one-hand `human.*` keys
    for key, shape in human.items():
        assert tuple(f[key]["shape"]) == shape, key
        assert f[key]["dtype"] == ("bool" if shape == (1,) else "float32"), key
    assert f["human.arm1.landmarks_2d"]["names"][:3] == ["lm0_u", "lm0_v", "lm1_u"]
    assert f["human.arm0.wrist_pose"]["names"][:3] == ["x", "y", "z"]
    # Both arms' action blocks and state, named by arm.
    arm = oat_envs.BIMANUAL_ROBOTS["bimanual_ur5e_2f85"].arms[0].robot
    per_arm = 9 + len(arm.hand_actuator_names)
    names = f["action"]["names"]
    assert len(names) == 2 * per_arm == f["action"]["shape"][0]
    assert names[0] == "arm0.wrist_x" and names[per_arm] == "arm1.wrist_x"
    state = f["observation.state"]["names"]
    assert {"arm0.ee.x", "arm1.ee.x"} <= set(state)


def _base_r_camera_below() -> np.ndarray:
    """base_R_camera of the "below" placement from its geometry (oat_teleop/mapping.py's
    docstring): the camera looks up (camera z = base +z), image down is towards the operator
    (camera y = base -x, the base's x pointing away from the operator); x = y × z."""
    cam_y, cam_z = np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    return np.stack([np.cross(cam_y, cam_z), cam_y, cam_z], axis=1)


def _follow_error(c: dict, names: list[str], arm: str, hand: str, lag: int = 20) -> float:
    """How far arm `arm`'s recorded ee target moves from what hand `hand`'s recorded wrist
    motion would give through the clutch mapping (Δp_robot = s R Δp_hand), over `lag`-step
    windows while both are engaged with a valid hand: sum |error| / sum |Δp_robot|."""
    start = names.index(f"{arm}.wrist_x")
    act = c["action"][:, start : start + 3]
    wrist = c[f"human.{hand}.wrist_pose"][:, :3]
    ok = np.ones(len(act), bool)
    for k in {arm, hand}:
        ok &= c[f"human.{k}.valid"].ravel() & c[f"human.{k}.engaged"].ravel()
    ep = c["episode_index"].ravel()
    t = np.arange(len(act) - lag)
    t = t[(ep[t] == ep[t + lag]) & ok[t] & ok[t + lag]]
    assert len(t) > 60, f"only {len(t)} windows with {arm} and {hand} engaged"
    d_robot = act[t + lag] - act[t]
    d_hand = SCALE * (wrist[t + lag] - wrist[t]) @ _base_r_camera_below().T
    return float(
        np.linalg.norm(d_robot - d_hand, axis=1).sum() / np.linalg.norm(d_robot, axis=1).sum()
    )


@pytest.mark.xdist_group("handover_dataset")
def test_each_arms_recorded_target_follows_its_own_hand(handover_dataset: Path):
    """arm0's recorded ee target moves as the right hand's recorded wrist does (mapped by the
    clutch's scale and the camera placement), arm1's as the left hand's; paired the other way
    round the motions disagree: the human signal is stored under the arm it drove."""
    ds = LeRobotDataset(REPO_ID, root=handover_dataset, video_backend="pyav")
    c, names = _columns(handover_dataset), ds.meta.features["action"]["names"]
    own = {arm: _follow_error(c, names, arm, arm) for arm in ("arm0", "arm1")}
    pairs = (("arm0", "arm1"), ("arm1", "arm0"))
    swapped = {arm: _follow_error(c, names, arm, other) for arm, other in pairs}
    # Own hand: within the filters' lag and the wrist estimate's noise (0.25 / 0.48 measured).
    assert max(own.values()) < 0.7, (own, swapped)
    for arm in own:  # the other hand: >= 4x worse measured
        assert swapped[arm] > 2.5 * own[arm], (own, swapped)


@pytest.mark.xdist_group("handover_dataset")
def test_each_arms_landmarks_and_wrist_are_of_one_hand(handover_dataset: Path):
    """Per arm, the recorded wrist position projects (through the recorded camera intrinsics)
    onto that arm's own recorded wrist landmark, not the other hand's; frames without a hand
    are zeros with valid=False. arm1's hand is out of view for the first 4 s (it rests while
    arm0 picks the bar), arm0's is seen from the start."""
    c = _columns(handover_dataset)
    settings = json.loads((handover_dataset / "oat_settings.json").read_text())["sessions"][-1]
    k = settings["intrinsics"]
    assert settings["hands"] == {"arm0": "right", "arm1": "left"}
    dist = {}
    for arm in ("arm0", "arm1"):
        valid = c[f"human.{arm}.valid"].ravel()
        assert valid.sum() > 150, arm
        start = c["frame_index"].ravel() < 4 * 30
        if arm == "arm1":
            assert not valid[start].any()
        else:  # seen but for the detector model's own dropouts
            assert valid[start].mean() > 0.9, valid[start].mean()
        p = c[f"human.{arm}.wrist_pose"][valid, :3]
        uv = np.stack(
            [k["fx"] * p[:, 0] / p[:, 2] + k["cx"], k["fy"] * p[:, 1] / p[:, 2] + k["cy"]], 1
        )
        for hand in ("arm0", "arm1"):
            lm0 = c[f"human.{hand}.landmarks_2d"][valid, :2]
            seen = np.any(lm0 != 0, axis=1)
            dist[arm, hand] = float(np.median(np.linalg.norm(uv - lm0, axis=1)[seen]))
        assert not np.any(c[f"human.{arm}.wrist_pose"][~valid])
    assert dist["arm0", "arm0"] < 25 and dist["arm1", "arm1"] < 25, dist
    assert dist["arm0", "arm1"] > 60 and dist["arm1", "arm0"] > 60, dist


@pytest.mark.xdist_group("handover_dataset")
def test_lerobot_eval_runs_a_policy_trained_on_two_hand_demos(handover_dataset: Path, tmp_path):
    """ACT trains 3 steps on the two-episode dataset, and `lerobot-eval` runs the checkpoint in
    `gym_oat/Handover-v0` (both arms) for 2 episodes; pc_success agrees with the per-episode
    results and the rewards are those the env can give."""
    from lerobot_cli import run_eval, train_toy_act

    ckpt = train_toy_act(REPO_ID, handover_dataset, tmp_path / "train", 900)
    cams = ["--env.cameras=front", "--env.camera_height=48", "--env.camera_width=64"]
    overall, m = run_eval(ckpt, tmp_path / "eval", 2, ["--env.task=Handover-v0", *cams], 900)
    # Ground truth from the env: 20 steps (0.67 s) cannot hand the bar over (the expert needs
    # ~15 s), so no success; each step's reward is is_success + reach (0, 0.1] + place (0, 0.2]
    # (oat_envs/tasks/handover.py), so an episode's max is in (0, 0.3] and its sum within 20x.
    assert overall["pc_success"] == 0.0 and not any(m["successes"])
    for max_r, sum_r in zip(m["max_rewards"], m["sum_rewards"], strict=True):
        assert 0.0 < max_r <= 0.3 and 0.0 < sum_r <= 20 * max_r + 1e-9, (max_r, sum_r)


def test_two_arm_task_refuses_one_hand_interfaces_with_one_line():
    """What two arms cannot record yet is refused before anything starts, in one line."""
    r = _collect("--task", "lift-box", "--interface", "keyboard", "--episodes", "1", timeout=300)
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("collect: error: --task lift-box has two arms: --interface keyboard")
    assert "--interface oat" in last
