"""The IL recipe's record of a run's training time across `lerobot-train` processes
(`benchmarks.il.run.train_segments` / `checkpoint_info` / `resumable`), on run folders laid
out as lerobot-train leaves them, with known start times, checkpoint times and logged losses."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from benchmarks.il.run import checkpoint_info, resumable

T0 = 1_700_000_000.0  # the first process's start [epoch s]


def _checkpoint(run: Path, step: int, at: float) -> Path:
    """A checkpoint folder at `step` whose weights were written at time `at`; `last` -> it."""
    ckpts = run / "train" / "checkpoints"
    model = ckpts / f"{step:06d}" / "pretrained_model"
    model.mkdir(parents=True)
    (model / "train_config.json").write_text("{}")
    (model / "model.safetensors").write_bytes(b"")
    os.utime(model / "model.safetensors", (at, at))
    state = ckpts / f"{step:06d}" / "training_state"
    state.mkdir()
    (state / "training_step.json").write_text(json.dumps({"step": step}))
    last = ckpts / "last"
    if last.is_symlink():
        last.unlink()
    last.symlink_to(f"{step:06d}")
    return model


def _log(run: Path, name: str, losses: list[float], at: float) -> None:
    lines = [
        f"INFO step:{(i + 1) * 100} smpl:1K loss:{v:.3f} grdn:1.0 lr:3e-4"
        for i, v in enumerate(losses)
    ]
    (run / name).write_text("\n".join(lines) + "\n")
    os.utime(run / name, (at, at))


def test_a_stopped_run_is_closed_at_its_last_checkpoint_and_resumable(tmp_path):
    run = tmp_path / "stopped"
    run.mkdir()
    (run / "train_start.txt").write_text(f"{T0}\n")
    _checkpoint(run, 300, T0 + 90.0)  # saved 90 s in, at step 300
    _log(run, "train.log", [0.9, 0.5, 0.4, 0.35], T0 + 120.0)  # killed at ~step 400
    step, info = checkpoint_info(run, run / "train" / "checkpoints" / "000300" / "pretrained_model")
    assert (step, info) == (300, {"train_wall_s": 90.0, "loss": 0.4})
    segments, now = resumable(run, 600)
    assert now == 300
    assert segments == [
        {
            "from": 0,
            "start": T0,
            "log": "train.log",
            "to": 300,
            "wall_s": 90.0,
            "loss": 0.4,
            "stopped": True,
        }
    ]
    with pytest.raises(SystemExit, match="--steps > 300"):
        resumable(run, 300)


def test_a_fresh_log_is_a_run_still_training(tmp_path):
    run = tmp_path / "running"
    run.mkdir()
    (run / "train_start.txt").write_text(f"{time.time() - 60:.1f}\n")
    _checkpoint(run, 100, time.time() - 10)
    _log(run, "train.log", [0.9], time.time())
    with pytest.raises(SystemExit, match="still training"):
        resumable(run, 200)


def test_checkpoints_of_a_resumed_run_sum_the_processes_without_the_pause(tmp_path):
    run = tmp_path / "resumed"
    run.mkdir()
    _checkpoint(run, 200, T0 + 50.0)
    _checkpoint(run, 400, T0 + 1000.0 + 40.0)  # the resume began at T0 + 1000: 40 s to 400
    _checkpoint(run, 600, T0 + 1000.0 + 70.0)
    _log(run, "train.log", [0.9, 0.5], T0 + 50.0)
    _log(run, "train_resume_600.log", [0.4, 0.3, 0.2, 0.1], T0 + 1070.0)
    segments = [
        {"from": 0, "to": 200, "start": T0, "log": "train.log", "wall_s": 50.0, "loss": 0.5},
        {
            "from": 200,
            "to": 600,
            "start": T0 + 1000.0,
            "log": "train_resume_600.log",
            "wall_s": 71.0,
            "loss": 0.1,
        },
    ]
    (run / "train_info.json").write_text(json.dumps({"segments": segments}))
    ckpt = run / "train" / "checkpoints"
    assert checkpoint_info(run, ckpt / "000200" / "pretrained_model") == (
        200,
        {"train_wall_s": 50.0, "loss": 0.5},
    )
    # on the way through the second process: 50 s + 40 s, the loss logged at step 400
    assert checkpoint_info(run, ckpt / "000400" / "pretrained_model") == (
        400,
        {"train_wall_s": 90.0, "loss": 0.3},
    )
    assert checkpoint_info(run, ckpt / "000600" / "pretrained_model") == (
        600,
        {"train_wall_s": 121.0, "loss": 0.1},
    )
