"""Durability under SIGKILL: real `collect` processes killed at random moments.

Each run records pick-place with the synthetic operator (one 48x64 camera, so a run is short),
is sent SIGKILL at a random point (after 0, 1 or 2 kept episodes, plus a random fraction of an
episode's wall time), then `collect repair ROOT` runs as a user would and the dataset is opened
with LeRobot's own `LeRobotDataset`. A run passes when it loads, every episode `collect`
reported kept is in it with its length, and nothing of the killed episode is.

    uv run python -m benchmarks.bench_kill --runs 20     # tests/collect/test_durability.py: 2
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
KEPT_LINE = re.compile(r"episode (\d+) \(seed \d+\): .* after ([\d.]+) s, kept$", re.M)
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}


def collect_cmd(root: Path, episodes: int = 3, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "collect",
        "--view",
        "none",
        "--task",
        "pick-place",
        "--source",
        "synthetic",
        "--cameras",
        "front",
        "--camera-size",
        "48x64",
        "--episodes",
        str(episodes),
        "--root",
        str(root),
        *extra,
    ]


@dataclass
class KillRun:
    after_kept: int  # the kill came this many logged kept episodes into the run...
    delay_s: float  # ...plus this long
    reported_kept: int  # episodes `collect` said it kept before the kill
    loaded: int  # episodes LeRobotDataset loads after `collect repair`
    frames_match: bool  # each reported episode has the length `collect` reported (0.1 s log)
    repair: str  # what `collect repair` printed
    exited_before_kill: bool

    @property
    def ok(self) -> bool:
        # The episode being finalized at the kill may be complete on disk but not yet
        # reported: it may be kept (loaded = reported + 1) but never half of it.
        return self.frames_match and self.loaded in (self.reported_kept, self.reported_kept + 1)


def _kept(log_path: Path) -> list[tuple[int, float]]:
    return [(int(i), float(t)) for i, t in KEPT_LINE.findall(log_path.read_text())]


def kill_run(root: Path, after_kept: int, fraction: float, fps: int = 30) -> KillRun:
    """Start `collect`, SIGKILL it `fraction` of an episode's wall time after its
    `after_kept`-th kept episode (after creating `root` when 0), repair, load.

    Counting from progress, not from the start, puts the kill at the same point of the run
    however loaded the machine is; fraction in [0, 1.1] covers recording, saving and
    finalizing the next episode, and reopening the dataset.
    """
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    log_path = root.with_suffix(".log")
    exited = False
    with log_path.open("w") as log:
        proc = subprocess.Popen(collect_cmd(root), cwd=REPO, env=ENV, stdout=log, stderr=log)
        while not root.exists() and proc.poll() is None:
            time.sleep(0.05)
        marks = [time.perf_counter()]  # the creation, then each kept episode's log line
        while len(marks) - 1 < after_kept and proc.poll() is None:
            time.sleep(0.05)
            while len(marks) - 1 < len(_kept(log_path)):
                marks.append(time.perf_counter())
        episode_s = marks[-1] - marks[-2] if len(marks) > 1 else 12.0  # 12 s: a guess for ep. 0
        delay = fraction * episode_s
        try:
            proc.wait(timeout=delay)
            exited = True
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
    kept = _kept(log_path)
    rep = subprocess.run(
        [sys.executable, "-m", "collect", "repair", str(root)],
        cwd=REPO,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    args = (after_kept, delay, len(kept))
    if rep.returncode != 0:
        return KillRun(*args, -1, False, rep.stderr.strip(), exited)
    if not (root / "meta" / "info.json").is_file():
        return KillRun(*args, 0, not kept, rep.stdout.strip(), exited)
    ds = LeRobotDataset("local/kill", root=root, video_backend="pyav")
    lengths = [int(ds.meta.episodes[i]["length"]) for i in range(ds.num_episodes)]
    # the k-th kept attempt is the dataset's episode k (a dropped attempt has a log number,
    # not a dataset episode)
    match = all(
        k < len(lengths) and abs(lengths[k] - t * fps) <= 0.05 * fps + 0.5
        for k, (_, t) in enumerate(kept)
    ) and ds.num_frames == sum(lengths)
    if ds.num_episodes:  # the last frame of the last episode decodes (its video is whole)
        ds[len(ds) - 1]
    return KillRun(*args, ds.num_episodes, match, rep.stdout.strip(), exited)


def main(argv: list[str] | None = None) -> int:
    import random
    import tempfile

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    failures = 0
    print("| run | killed after | reported kept | loaded after repair | ok | repair |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.runs):
            t0 = time.perf_counter()
            r = kill_run(Path(tmp) / f"run{i}", rng.randrange(3), rng.uniform(0.0, 1.1))
            failures += not r.ok
            note = " (exited first)" if r.exited_before_kill else ""
            print(
                f"| {i} | {r.after_kept} kept + {r.delay_s:.1f} s{note} | {r.reported_kept} | "
                f"{r.loaded} | "
                f"{'yes' if r.ok else 'NO'} | {r.repair.removeprefix('collect repair: ')} "
                f"({time.perf_counter() - t0:.0f} s) |",
                flush=True,
            )
    print(f"\n{args.runs - failures}/{args.runs} runs loaded with every reported episode")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
