"""Scaling of synthetic collection on Ray, and of the merge, with the model for a cluster.

    uv run python -m benchmarks.bench_scaling --episodes 4 --pairs 1   # -> results/scaling.md

1. Demos per hour with `collect --workers 1` and `--workers 2` (real collect processes, the
   stack task with the default cameras), run interleaved (1, 2, 2, 1, ...) so that the load of a
   shared machine falls on both alike. Two figures per run: the collection rate collect prints
   (from the first task submitted to the last episode back) and the whole command's wall time
   (Ray start-up and the merge included).
2. The merge (`collect.merge.merge`, i.e. LeRobot's `aggregate_datasets` plus the provenance)
   of 10, 100 and 1000 tiny episodes (state-only, 5 frames each), split into 10 shards, and
   1000 episodes in 100 shards: what the merge costs per episode and per shard.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1"}
RATE = re.compile(r"kept (\d+)/(\d+) episodes .* with (\d+) workers in ([\d.]+) s")


def collect_run(workers: int, episodes: int, root: Path) -> dict:
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", "--task", "stack"]
    cmd += ["--source", "synthetic", "--episodes", str(episodes), "--root", str(root)]
    cmd += ["--workers", str(workers)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    m = RATE.search(r.stderr)
    if r.returncode != 0 or m is None:
        raise RuntimeError(f"collect --workers {workers} failed:\n{r.stderr[-2000:]}")
    kept, attempts, _, collect_s = int(m[1]), int(m[2]), int(m[3]), float(m[4])
    shutil.rmtree(root)
    return {"workers": workers, "kept": kept, "attempts": attempts, "collect_s": collect_s,
            "wall_s": wall}  # fmt: skip


def tiny_dataset(root: Path, episodes: int, frames: int = 5) -> None:
    """A state-only LeRobot dataset written by LeRobot itself (what the merge reads)."""
    import numpy as np
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    features = {
        "observation.state": {"dtype": "float32", "shape": (8,), "names": None},
        "action": {"dtype": "float32", "shape": (7,), "names": None},
    }
    ds = LeRobotDataset.create("local/tiny", fps=30, features=features, root=root,
                               robot_type="ur5e_2f85", use_videos=False)  # fmt: skip
    rng = np.random.default_rng(episodes)
    for _ in range(episodes):
        for _ in range(frames):
            ds.add_frame({"observation.state": rng.random(8, dtype=np.float32),
                          "action": rng.random(7, dtype=np.float32), "task": "stack"})  # fmt: skip
        ds.save_episode()
    ds.finalize()


def merge_time(episodes: int, shards: int, work: Path) -> float:
    from collect.merge import merge

    roots = []
    for k in range(shards):
        root = work / f"shard{k:03d}"
        tiny_dataset(root, episodes // shards)
        roots.append(root)
    out = work / "merged"
    t0 = time.perf_counter()
    n = merge(out, roots)
    dt = time.perf_counter() - t0
    assert n == episodes, (n, episodes)
    shutil.rmtree(work)
    return dt


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=4, help="episodes per collect run")
    p.add_argument("--pairs", type=int, default=1, help="interleaved (1, 2) worker pairs")
    p.add_argument("--skip-collect", action="store_true")
    p.add_argument("--skip-merge", action="store_true")
    p.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "scaling.md")
    a = p.parse_args(argv)
    load0 = os.getloadavg()[0]
    lines = ["## Scaling: parallel collection on Ray and the merge", ""]
    tmp = Path(tempfile.mkdtemp(prefix="oat_scaling_"))
    try:
        return _run(a, lines, load0, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # also after --skip-merge or a failed run


def _run(a: argparse.Namespace, lines: list[str], load0: float, tmp: Path) -> int:
    if not a.skip_collect:
        runs = []
        for i in range(a.pairs):
            for w in (1, 2) if i % 2 == 0 else (2, 1):
                runs.append(collect_run(w, a.episodes, tmp / f"run{len(runs)}"))
                print(runs[-1], file=sys.stderr, flush=True)
        lines += [
            f"Stack, synthetic operator, default cameras, {a.episodes} episodes per run, "
            f"{a.pairs} interleaved pair(s); load average {load0:.1f} at the start on "
            f"{os.cpu_count()} cores (a shared machine). Command: `uv run python -m "
            f"benchmarks.bench_scaling --episodes {a.episodes} --pairs {a.pairs}`.",
            "",
            "| workers | kept / attempted | collect s | demos/hour (collect) | wall s "
            "(with Ray start + merge) | demos/hour (wall) |",
            "|---|---|---|---|---|---|",
        ]
        for r in runs:
            lines.append(
                f"| {r['workers']} | {r['kept']}/{r['attempts']} | {r['collect_s']:.0f} | "
                f"{3600 * r['kept'] / r['collect_s']:.0f} | {r['wall_s']:.0f} | "
                f"{3600 * r['kept'] / r['wall_s']:.0f} |"
            )
        for w in (1, 2):
            mine = [r for r in runs if r["workers"] == w]
            rate = sum(r["kept"] for r in mine) / sum(r["collect_s"] for r in mine) * 3600
            lines.append(f"\n{w} worker(s): {rate:.0f} demos/hour (collect rate, all runs)")
        lines.append("")
    if a.skip_merge:
        a.out.write_text("\n".join(lines) + "\n")
        print("\n".join(lines))
        return 0
    lines += [
        "Merge (`collect.merge.merge` = LeRobot `aggregate_datasets` + provenance), tiny "
        "state-only episodes of 5 frames:",
        "",
        "| episodes | shards | merge s | ms / episode |",
        "|---|---|---|---|",
    ]
    for episodes, shards in ((10, 10), (100, 10), (1000, 10), (1000, 100)):
        dt = merge_time(episodes, shards, tmp / f"m{episodes}_{shards}")
        lines.append(f"| {episodes} | {shards} | {dt:.2f} | {1000 * dt / episodes:.1f} |")
        print(lines[-1], file=sys.stderr, flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
