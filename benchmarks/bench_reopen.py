"""What the recorder's durability costs per kept episode, by how many episodes the dataset holds.

    uv run python -m benchmarks.bench_reopen --episodes 1000   # -> results/reopen.md

`collect.recorder.EpisodeRecorder` makes every kept episode durable (it survives a SIGKILL) by
finalizing the LeRobot dataset after it and reopening it with `LeRobotDataset.resume` at the
next frame. This records tiny state-only episodes (the stack task's real features, human
signal included, `--frames` frames each) through the recorder itself, and times per episode:

* save: `EpisodeRecorder.save_episode` (LeRobot's `save_episode`, `finalize`, the info backup);
* reopen: the episode's first `add_frame`, which reopens the dataset, minus the median cost of
  the other frames.

The table gives the medians over the `--window` episodes before each checkpoint (the number of
episodes already in the dataset), in wall and CPU time of this process. At the end the dataset
is loaded with `LeRobotDataset` and checked to hold every episode.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CHECKPOINTS = (10, 100, 500, 1000, 2000, 5000)


def _spec():
    from collect.recorder import DatasetSpec
    from collect.session import make_env

    env = make_env("stack", "ur5e_2f85", ("front",), None, obs_type="state")
    obs, _ = env.reset(seed=0)
    spec = DatasetSpec.from_env(env, fps=30)
    action = env.action_space.sample()
    env.close()
    return spec, obs, action


def run(episodes: int, frames: int, root: Path) -> list[dict]:
    from collect.recorder import EpisodeRecorder, human_signal

    spec, obs, action = _spec()
    human = human_signal(None, None)
    rows = []
    with EpisodeRecorder(root, "local/bench_reopen", spec) as rec:
        for i in range(episodes):
            frame_wall, frame_cpu = [], []
            for k in range(frames):
                w0, c0 = time.perf_counter(), time.process_time()
                rec.add_frame(obs, action, 0.0, k == frames - 1, False, human)
                frame_wall.append(time.perf_counter() - w0)
                frame_cpu.append(time.process_time() - c0)
            w0, c0 = time.perf_counter(), time.process_time()
            rec.save_episode()
            save_wall, save_cpu = time.perf_counter() - w0, time.process_time() - c0
            rest_wall = statistics.median(frame_wall[1:])
            rest_cpu = statistics.median(frame_cpu[1:])
            rows.append({
                "episodes_before": i,
                "reopen_wall": frame_wall[0] - rest_wall if i else 0.0,
                "reopen_cpu": frame_cpu[0] - rest_cpu if i else 0.0,
                "save_wall": save_wall,
                "save_cpu": save_cpu,
                "frame_wall": rest_wall,
            })  # fmt: skip
            if (i + 1) in CHECKPOINTS:
                print(f"{i + 1} episodes: {_summary(rows[-10:])}", file=sys.stderr, flush=True)
    return rows


def _summary(rows: list[dict]) -> str:
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    return (
        f"save {med['save_wall']:.3f} s, reopen {med['reopen_wall']:.3f} s "
        f"(CPU {med['save_cpu']:.3f} + {med['reopen_cpu']:.3f} s)"
    )


def table(rows: list[dict], window: int) -> list[str]:
    lines = [
        "| episodes in the dataset | save s (wall) | reopen s (wall) | save + reopen s (wall) "
        "| save + reopen s (CPU) | time to record them all s (wall) |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    cumulative = np.cumsum([r["save_wall"] + r["reopen_wall"] + 5 * r["frame_wall"] for r in rows])
    for c in CHECKPOINTS:
        if c > len(rows):
            break
        sel = rows[max(0, c - window) : c]
        med = {k: statistics.median(r[k] for r in sel) for k in sel[0]}
        both_wall = statistics.median(r["save_wall"] + r["reopen_wall"] for r in sel)
        both_cpu = statistics.median(r["save_cpu"] + r["reopen_cpu"] for r in sel)
        lines.append(
            f"| {c} | {med['save_wall']:.3f} | {med['reopen_wall']:.3f} | {both_wall:.3f} | "
            f"{both_cpu:.3f} | {cumulative[c - 1]:.0f} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--frames", type=int, default=5, help="frames per episode")
    p.add_argument("--window", type=int, default=10, help="episodes per median")
    p.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "reopen.md")
    a = p.parse_args(argv)
    if a.episodes < 1 or a.frames < 2 or a.window < 1:
        p.error("--episodes and --window must be at least 1, --frames at least 2")
    load0 = os.getloadavg()[0]
    tmp = Path(tempfile.mkdtemp(prefix="oat_reopen_"))
    try:
        t0 = time.perf_counter()
        rows = run(a.episodes, a.frames, tmp / "ds")
        total = time.perf_counter() - t0
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        ds = LeRobotDataset("local/bench_reopen", root=tmp / "ds", video_backend="pyav")
        assert ds.meta.total_episodes == a.episodes and ds.num_frames == a.episodes * a.frames
        n_files = sum(1 for _ in (tmp / "ds").rglob("*.parquet"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    lines = [
        f"Recorder finalize + reopen per kept episode: {a.episodes} state-only episodes of "
        f"{a.frames} frames (stack, ur5e_2f85 features), medians of the {a.window} episodes "
        f"before each checkpoint. `uv run python -m benchmarks.bench_reopen --episodes "
        f"{a.episodes}`; {time.strftime('%Y-%m-%d')}, load average {load0:.1f} -> "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; {total:.0f} s in all; the "
        f"dataset ended with {n_files} parquet files and loaded with every episode.",
        "",
        *table(rows, a.window),
    ]
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
