"""How `collect` ends and keeps episodes: `--keep-failed` and `--success-hold`, checked on the
written dataset (LeRobotDataset) and its episode log, with the task state recomputed from the
recorded object poses rather than taken from the loop's own counters."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hand_script import HOME, write_replay
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from collect.__main__ import main as collect_main
from oat_envs.tasks.take_knife import HANDLE_HALF, HOLD_STEPS, LIFT_HEIGHT

SMALL = ["--view", "none", "--quiet", "--cameras", "front", "--camera-size", "32x32"]


def _episodes(root: Path) -> list[dict]:
    return [json.loads(x) for x in (root / "oat_episodes.jsonl").read_text().splitlines()]


def _column(ds: LeRobotDataset, key: str) -> np.ndarray:
    return np.stack([np.asarray(v) for v in ds.hf_dataset[key]])


def test_keep_failed_keeps_and_logs_failed_episodes_and_without_it_they_are_dropped(tmp_path):
    # A hand held still (a replay): 1 s episodes of pick-place can only fail (the cube stays
    # where it was placed, outside the bin).
    replay = write_replay(tmp_path / "still.jsonl", np.repeat(HOME[None], 200, axis=0))
    common = ["--task", "pick-place", "--source", f"replay:{replay}", "--episodes", "2"]
    common += ["--max-attempts", "2", "--max-steps", "30", *SMALL]
    root = tmp_path / "ds"
    assert collect_main([*common, "--keep-failed", "--root", str(root)]) == 0
    log = _episodes(root)
    assert [(e["seed"], e["success"], e["kept"], e["reason"]) for e in log] == [
        (0, False, True, "time limit"),
        (1, False, True, "time limit"),
    ]
    ds = LeRobotDataset("local/oat_pick_place_ur5e_2f85", root=root)
    assert ds.meta.total_episodes == 2 and len(ds) == 60
    assert not _column(ds, "next.success").any()
    # failed by the physics too: the cube, placed outside the bin, never moved
    names = ds.meta.features["observation.environment_state"]["names"]
    state = _column(ds, "observation.environment_state")
    cube = state[:, names.index("object.x") : names.index("object.z") + 1]
    for k in (0, 30):
        assert np.abs(cube[k : k + 30] - cube[k]).max() < 2e-3

    # Without --keep-failed (appending to the same dataset): logged as failed, not kept.
    assert collect_main([*common, "--resume", "--root", str(root)]) == 1  # fewer than asked
    assert [(e["seed"], e["success"], e["kept"]) for e in _episodes(root)[2:]] == [
        (2, False, False),
        (3, False, False),
    ]
    ds = LeRobotDataset("local/oat_pick_place_ur5e_2f85", root=root)
    assert ds.meta.total_episodes == 2 and len(ds) == 60


def test_success_hold_ends_the_episode_that_many_frames_after_success(tmp_path: Path):
    """take-knife by the synthetic operator with --success-hold 0.5 s (15 steps at 30 Hz).
    From the recorded knife height alone: the task succeeds once the handle has been 10 cm up
    for HOLD_STEPS steps (its definition), and the episode must end exactly 15 steps into that
    success."""
    root = tmp_path / "knife"
    argv = ["--task", "take-knife", "--source", "synthetic", "--episodes", "1"]
    argv += ["--max-attempts", "1", "--success-hold", "0.5", "--root", str(root), *SMALL]
    assert collect_main(argv) == 0
    (episode,) = _episodes(root)
    assert episode["kept"] and episode["reason"] == "success"
    ds = LeRobotDataset("local/oat_take_knife_ur5e_2f85", root=root)
    names = ds.meta.features["observation.environment_state"]["names"]
    z = _column(ds, "observation.environment_state")[:, names.index("knife.z")]
    n = len(z)  # frame j holds the state before step j+1 = after step j (j >= 1)
    lifted = z - HANDLE_HALF[2] >= LIFT_HEIGHT
    assert lifted[-1] and not lifted[0]
    first_lifted = int(np.flatnonzero(~lifted)[-1]) + 1  # lifted from this step on, to the end
    first_success = first_lifted + HOLD_STEPS - 1  # the task's success begins at this step
    assert n == first_success + 15 - 1, (n, first_lifted)
    success = _column(ds, "next.success").reshape(-1)
    assert success.sum() == 15 and success[-15:].all()  # the env agrees, held 15 steps
    assert _column(ds, "next.done").reshape(-1).nonzero()[0].tolist() == [n - 1]
