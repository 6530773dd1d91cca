"""`collect` end to end: the synthetic operator through the OAT pipeline into a LeRobot dataset."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import av
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}


def _collect(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", *args]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=timeout)


def _episodes_log(root: Path) -> list[dict]:
    path = root / "oat_episodes.jsonl"
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


@pytest.fixture(scope="module")
def stack_dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("collect") / "stack"
    r = _collect("--task", "stack", "--source", "synthetic", "--episodes", "3", "--root", str(root))
    assert r.returncode == 0, r.stderr[-3000:]
    return root


@pytest.mark.xdist_group("collect_stack_dataset")
def test_dataset_has_the_promised_features_and_episodes(stack_dataset: Path):
    from collect.recorder import HUMAN_KEYS

    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=stack_dataset, video_backend="pyav")
    assert ds.num_episodes == 3
    expected = {
        "observation.state",
        "observation.environment_state",
        "observation.images.front",
        "observation.images.wrist",
        "action",
        "next.reward",
        "next.done",
        "next.success",
        *HUMAN_KEYS,
    }
    defaults = {"timestamp", "frame_index", "episode_index", "index", "task_index"}
    assert set(ds.meta.features) == expected | defaults
    assert ds.meta.fps == 30 and ds.meta.robot_type == "ur5e_2f85"
    assert len(ds.meta.features["action"]["names"]) == 10
    settings = json.loads((stack_dataset / "oat_settings.json").read_text())["sessions"][0]
    assert settings["interface"] == "oat" and "intrinsics" in settings
    log = _episodes_log(stack_dataset)
    assert [e["kept"] for e in log].count(True) == 3 and all(e["success"] for e in log if e["kept"])


@pytest.mark.xdist_group("collect_stack_dataset")
def test_episodes_end_in_success_with_monotonic_timestamps(stack_dataset: Path):
    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=stack_dataset, video_backend="pyav")
    hf = ds.hf_dataset.with_format("numpy")
    ep = np.asarray(hf["episode_index"])
    ts = np.asarray(hf["timestamp"], dtype=np.float64)
    success = np.asarray(hf["next.success"]).reshape(-1)
    valid = np.asarray(hf["human.valid"]).reshape(-1)
    for e in range(3):
        sel = ep == e
        np.testing.assert_allclose(np.diff(ts[sel]), 1 / 30, atol=1e-4)
        assert ts[sel][0] == pytest.approx(0.0)
        assert success[sel][-10:].all(), "success must hold over the last 1/3 s"
        assert valid[sel].mean() > 0.8  # the synthetic operator drops a few frames on purpose


@pytest.mark.xdist_group("collect_stack_dataset")
def test_video_frame_counts_equal_dataset_frame_counts(stack_dataset: Path):
    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=stack_dataset, video_backend="pyav")
    for cam in ("front", "wrist"):
        key = f"observation.images.{cam}"
        files = sorted((stack_dataset / "videos" / key).rglob("*.mp4"))
        n_video = 0
        for f in files:
            with av.open(str(f)) as c:
                n_video += sum(1 for _ in c.decode(video=0))
        assert n_video == len(ds), f"{key}: {n_video} video frames for {len(ds)} dataset frames"


@pytest.mark.xdist_group("collect_stack_dataset")
def test_recorded_actions_replay_to_the_recorded_trajectory(stack_dataset: Path):
    import gymnasium as gym

    import oat_envs  # noqa: F401

    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=stack_dataset, video_backend="pyav")
    hf = ds.hf_dataset.with_format("numpy")
    ep = np.asarray(hf["episode_index"])
    states = np.asarray(hf["observation.state"])
    actions = np.asarray(hf["action"])
    seed = next(e["seed"] for e in _episodes_log(stack_dataset) if e["kept"])
    env = gym.make("oat_envs/Stack-v0")
    obs, _ = env.reset(seed=seed)
    sel = np.flatnonzero(ep == 0)
    errs = []
    for i in sel:
        errs.append(np.max(np.abs(obs["agent_pos"] - states[i])))
        obs, *_ = env.step(actions[i].astype(np.float64))
    env.close()
    # float32 storage of actions is the only difference: the replay stays within 1e-3.
    assert max(errs) < 1e-3, f"max state deviation {max(errs):.2e}"


def _start(root: Path, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", "--task", "stack"]
    cmd += ["--source", "synthetic", "--root", str(root), *extra]
    return subprocess.Popen(cmd, cwd=REPO, env=ENV, stderr=subprocess.PIPE, text=True)


def _interrupt_after(proc: subprocess.Popen, root: Path, n_kept: int, sig: int) -> str:
    deadline = time.time() + 400
    while sum(e["kept"] for e in _episodes_log(root)) < n_kept:
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.time() < deadline, "collect did not finish its episodes in time"
        time.sleep(0.2)
    time.sleep(1.0)  # well inside the next episode
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    return err


# Short kept episodes (8 s of simulated time, ~3 s here) with one small camera: the signal lands
# in episode 3 (1 s after episode 2 is logged) of a dataset that still writes video.
SHORT = ["--cameras", "front", "--camera-size", "48x64", "--max-steps", "240", "--keep-failed"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_episode_3_keeps_the_first_2_and_resume_appends(tmp_path: Path, sig):
    root = tmp_path / "ds"
    err = _interrupt_after(_start(root, "--episodes", "5", *SHORT), root, 2, sig)
    assert "interrupted" in err
    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=root, video_backend="pyav")
    assert ds.num_episodes == 2
    if sig == signal.SIGTERM:
        return
    seeds_before = [e["seed"] for e in _episodes_log(root)]
    r = _collect("--task", "stack", "--source", "synthetic", "--root", str(root), "--episodes", "1",
                 "--resume", *SHORT)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    ds = LeRobotDataset("local/oat_stack_ur5e_2f85", root=root, video_backend="pyav")
    assert ds.num_episodes == 3
    new_seeds = [e["seed"] for e in _episodes_log(root)][len(seeds_before) :]
    assert min(new_seeds) > max(seeds_before), "a resumed session must not repeat seeds"


def test_existing_root_without_resume_and_unwritable_root_are_refused(tmp_path: Path):
    root = tmp_path / "exists"
    root.mkdir()
    r = _collect("--task", "stack", "--source", "synthetic", "--root", str(root))
    assert r.returncode == 2 and "--resume" in r.stderr
    r = _collect("--task", "stack", "--source", "synthetic", "--root", "/proc/oat_ds")
    assert r.returncode == 2 and "cannot write" in r.stderr


@pytest.mark.xdist_group("collect_stack_dataset")
def test_lerobot_train_and_eval_run_offline_on_a_collected_dataset(stack_dataset: Path, tmp_path):
    """The imitation-learning feed: ACT trains a few steps on the CPU, and the checkpoint runs
    back in our env through lerobot-eval (the gym_oat plugin)."""
    from lerobot_cli import run_eval, train_toy_act

    ckpt = train_toy_act("local/oat_stack_ur5e_2f85", stack_dataset, tmp_path / "train", 600)
    overall, m = run_eval(ckpt, tmp_path / "eval", 1, ["--env.task=Stack-v0"], 600)
    # Ground truth from the env, not from lerobot's aggregation: 20 steps (0.67 s) cannot
    # stack (the scripted expert needs ~10 s), so no success; each step's reward is
    # is_success + reach (0, 0.1] + align [0, 0.2], so the episode's max is in (0, 0.3] and
    # its sum within 20 x that: a success or reward not wired through the gym_oat bridge fails.
    assert overall["pc_success"] == 0.0 and not any(m["successes"])
    (max_r,), (sum_r,) = m["max_rewards"], m["sum_rewards"]
    assert 0.0 < max_r <= 0.3 and 0.0 < sum_r <= 20 * max_r + 1e-9, (max_r, sum_r)


def test_recorded_hand_stream_replays_to_identical_actions(tmp_path: Path):
    """--record-stream writes the operator's HandFrames; --source replay: re-runs them through
    the pipeline: the same seed gives the same actions, and the stream's end stops cleanly."""
    stream = tmp_path / "hand.jsonl"
    live, again = tmp_path / "live", tmp_path / "replayed"
    small = ("--cameras", "front", "--camera-size", "48x64")  # the cameras do not steer
    r = _collect("--task", "stack", "--source", "synthetic", "--episodes", "1", *small,
                 "--root", str(live), "--record-stream", str(stream))  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    r = _collect("--task", "stack", "--source", f"replay:{stream}", "--episodes", "2", *small,
                 "--root", str(again))  # fmt: skip
    # Episode 2 runs out of frames: 1 of the 2 asked for is kept, so the exit status is 1
    # (README: 0 only when all --episodes were kept).
    assert r.returncode == 1, r.stderr[-3000:]
    assert "hand source ended" in r.stderr and "kept 1/2" in r.stderr
    a = LeRobotDataset("local/oat_stack_ur5e_2f85", root=live, video_backend="pyav")
    b = LeRobotDataset("local/oat_stack_ur5e_2f85", root=again, video_backend="pyav")
    assert a.num_episodes == b.num_episodes == 1
    act_a = np.asarray(a.hf_dataset.with_format("numpy")["action"])
    act_b = np.asarray(b.hf_dataset.with_format("numpy")["action"])
    np.testing.assert_array_equal(act_a, act_b)


@pytest.mark.xdist_group("collect_stack_dataset")
def test_lerobot_dataset_viz_saves_a_rerun_recording(stack_dataset: Path, tmp_path):
    """`lerobot-dataset-viz` (rerun-sdk is a dependency) runs headless on a recorded dataset."""
    cmd = ["lerobot-dataset-viz", "--repo-id", "local/oat_stack_ur5e_2f85",
           "--root", str(stack_dataset), "--episode-index", "0", "--save", "1",
           "--output-dir", str(tmp_path), "--num-workers", "0"]  # fmt: skip
    env = {**ENV, "HF_HUB_OFFLINE": "1"}
    r = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    rrd = tmp_path / "local_oat_stack_ur5e_2f85_episode_0.rrd"
    assert rrd.read_bytes()[:4] == b"RRF2"  # a Rerun recording file
    assert rrd.stat().st_size > 100_000  # the episode's frames, not only a header


def _one_robot_per_hand_kind() -> list[str]:
    """The first robot of each end-effector kind other than the default robot's (recording
    takes ~1.5 min per robot; robots of one kind share the pipeline's code path)."""
    import oat_envs

    kinds = {oat_envs.ROBOTS[oat_envs.DEFAULT_ROBOT].end_effector}
    out = []
    for name, spec in oat_envs.ROBOTS.items():
        if spec.end_effector not in kinds:
            kinds.add(spec.end_effector)
            out.append(name)
    return out


@pytest.mark.xdist_group("collect_stack_dataset")
@pytest.mark.parametrize("robot", _one_robot_per_hand_kind())
def test_collect_records_with_every_robot(tmp_path: Path, robot: str):
    """`collect --robot <name>` as a user runs it (the default robot: `stack_dataset`), one
    robot per hand kind: one
    attempt with the synthetic operator through the pipeline and the robot's own retargeting
    config, kept whatever its outcome; the dataset names the robot and its hand actions."""
    import oat_envs

    root = tmp_path / robot
    r = _collect(
        "--task", "pick-place", "--robot", robot, "--source", "synthetic", "--episodes", "1",
        "--max-attempts", "1", "--keep-failed", "--cameras", "front", "--camera-size", "48x64",
        "--root", str(root),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    ds = LeRobotDataset(f"local/oat_pick_place_{robot}", root=root)
    spec = oat_envs.ROBOTS[robot]
    assert ds.meta.robot_type == robot and ds.meta.total_episodes == 1
    assert ds.meta.features["action"]["shape"] == (9 + len(spec.hand_actuator_names),)
    actions = np.stack([ds[i]["action"].numpy() for i in range(0, len(ds), 10)])
    hand = actions[:, 9:]
    lo, hi = np.array(spec.action_layout.hand_low), np.array(spec.action_layout.hand_high)
    assert np.all(np.isfinite(actions)) and np.all(hand >= lo - 1e-5) and np.all(hand <= hi + 1e-5)
    assert np.ptp(hand, axis=0).max() > 0.05 * (hi - lo).max()  # the retargeted hand moved
    settings = json.loads((root / "oat_settings.json").read_text())
    assert robot in json.dumps(settings)
