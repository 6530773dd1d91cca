"""LeRobot's own commands run as a user runs them: a toy ACT through `lerobot-train` on a
collected dataset, and its checkpoint back in our envs through `lerobot-eval` (gym_oat)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
ENV = {
    **os.environ,
    "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    "PYTHONUNBUFFERED": "1",
    "HF_HUB_OFFLINE": "1",
    "HF_DATASETS_OFFLINE": "1",
}


def train_toy_act(repo_id: str, root: Path, out: Path, timeout: float) -> Path:
    """3 ACT steps at batch 2 on the CPU, offline; the checkpoint's folder."""
    train = [
        str(BIN / "lerobot-train"),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        "--policy.type=act",
        "--policy.device=cpu",
        "--policy.pretrained_backbone_weights=null",
        "--policy.push_to_hub=false",
        "--policy.chunk_size=10",
        "--policy.n_action_steps=10",
        "--steps=3",
        "--batch_size=2",
        "--num_workers=0",
        "--save_freq=3",
        "--wandb.enable=false",
        f"--output_dir={out}",
    ]
    r = subprocess.run(
        train, cwd=out.parent, env=ENV, capture_output=True, text=True, timeout=timeout
    )
    assert r.returncode == 0, r.stderr[-3000:]
    ckpt = out / "checkpoints" / "last" / "pretrained_model"
    assert (ckpt / "model.safetensors").is_file()
    return ckpt


def run_eval(ckpt: Path, out: Path, n_episodes: int, env_args: list[str], timeout: float):
    """`lerobot-eval` of `ckpt` in `--env.type=oat` (20-step episodes); returns (overall,
    per-episode metrics) after checking that lerobot's aggregate agrees with its episodes."""
    evaluate = [
        str(BIN / "lerobot-eval"),
        f"--policy.path={ckpt}",
        "--policy.device=cpu",
        "--env.discover_packages_path=gym_oat",
        "--env.type=oat",
        *env_args,
        "--env.episode_length=20",
        f"--eval.n_episodes={n_episodes}",
        "--eval.batch_size=1",
        f"--output_dir={out}",
    ]
    r = subprocess.run(evaluate, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads((out / "eval_info.json").read_text())
    overall = info["overall"]
    (task,) = info["per_task"]
    m = task["metrics"]
    assert overall["n_episodes"] == n_episodes == len(m["successes"]) == len(m["max_rewards"])
    assert overall["pc_success"] == 100.0 * np.mean(m["successes"])
    return overall, m
