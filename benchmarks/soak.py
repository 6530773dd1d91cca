"""Soak: a long synthetic `collect` run with two cameras; memory, NaN and loop rate over time.

    uv run python -m benchmarks.soak --minutes 30

Runs the real `collect` (stack, synthetic operator, front + wrist cameras) as a subprocess,
samples its resident memory (/proc/PID/status VmRSS) each time an episode is logged, stops it
with SIGINT after `--minutes`, then loads the dataset with LeRobotDataset and checks every
numeric column for NaN. The loop rate of an episode is its frames over the wall time between
two log lines (so it includes saving the episode). Targets (issue 11): RSS growth <= 50 MB
after the first episode, no NaN, a steady loop rate.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_kill import ENV, REPO


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=30.0)
    p.add_argument(
        "--out", type=Path, default=REPO / "benchmarks" / "results" / "soak.json",
        help="where to write the per-episode series (wall s, RSS MB, frames); a PNG beside it",
    )  # fmt: skip
    p.add_argument(
        "--summarize", type=Path, default=None, metavar="JSON",
        help="print the table (and redraw the plot) of a series written before; no new run",
    )  # fmt: skip
    args = p.parse_args(argv)
    if args.summarize is not None:
        d = json.loads(args.summarize.read_text())
        wall, rss, frames = (np.array(d[k]) for k in ("wall_s", "rss_mb", "frames"))
        load = np.array(d["load"]) if "load" in d else None
        return _summarize(wall, rss, frames, d["nan"], load, args.summarize, d["head"])
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "soak"
        log_path = root / "oat_episodes.jsonl"
        cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", "--task", "stack",
               "--source", "synthetic", "--cameras", "front,wrist", "--episodes", "100000",
               "--max-attempts", "100000", "--root", str(root)]  # fmt: skip
        proc = subprocess.Popen(cmd, cwd=REPO, env=ENV, stderr=subprocess.PIPE, text=True)
        t_end = time.time() + 60 * args.minutes
        rows: list[tuple] = []  # (wall s, rss MB, frames, load average) per logged episode
        t0 = time.time()
        seen = 0
        while time.time() < t_end and proc.poll() is None:
            time.sleep(0.5)
            lines = log_path.read_text().splitlines() if log_path.is_file() else []
            for line in lines[seen:]:
                f = json.loads(line)["frames"]
                rows.append((time.time() - t0, _rss_mb(proc.pid), f, os.getloadavg()[0]))
            seen = len(lines)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=600)
        ds = LeRobotDataset("local/soak", root=root, video_backend="pyav")
        hf = ds.hf_dataset.with_format("numpy")
        nan = sum(
            int(np.isnan(np.asarray(hf[k], np.float64)).sum())
            for k, f in ds.meta.features.items()
            if f["dtype"] in ("float32", "float64")
        )
        n_eps = ds.num_episodes
    if len(rows) < 3:
        print(f"too few episodes ({len(rows)}) to judge; collect said:\n{err[-2000:]}")
        return 1
    wall, rss, frames, load = (np.array([r[i] for r in rows]) for i in range(4))
    head = (f"soak: {args.minutes:.1f} min requested, {wall[-1] / 60:.1f} min to the last episode, "
            f"{len(rows)} episodes logged, {n_eps} in the dataset")  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    series = dict(wall_s=wall.tolist(), rss_mb=rss.tolist(), frames=frames.tolist(), nan=nan,
                  load=load.tolist(), head=head)  # fmt: skip
    args.out.write_text(json.dumps(series))
    return _summarize(wall, rss, frames, nan, load, args.out, head)


def _summarize(wall, rss, frames, nan: int, load, out: Path, head: str) -> int:
    """The table. RSS is sampled when an episode is logged, which is sometimes inside the next
    episode's save (a transient of ~+50 MB while LeRobot finalizes): so growth is judged on
    like phases, the resting level (25th percentile) and the peak level (90th percentile) of
    the first and the last quarter of the episodes, and the largest single sample is shown."""
    hz = frames[1:] / np.diff(wall)
    q = max(2, len(rss) // 4)
    first, last = rss[1 : q + 1], rss[-q:]
    rest = float(np.percentile(last, 25) - np.percentile(first, 25))
    peak = float(np.percentile(last, 90) - np.percentile(first, 90))
    half = len(rss) // 2
    slope = float(np.polyfit(np.arange(half, len(rss)), rss[half:], 1)[0]) if half >= 2 else 0.0
    print(head)
    print("| quantity | value | target |")
    print("|---|---|---|")
    print(f"| RSS after episode 1 [MB] | {rss[0]:.0f} | |")
    print(f"| RSS growth, resting level (p25), first to last quarter [MB] | {rest:+.1f} | <= 50 |")
    print(f"| RSS growth, peak level (p90), first to last quarter [MB] | {peak:+.1f} | <= 50 |")
    print(f"| largest sample above episode 1 [MB] (includes a save transient) | "
          f"{rss[1:].max() - rss[0]:.1f} | |")  # fmt: skip
    print(f"| RSS slope over the second half [MB/episode] | {slope:+.2f} | ~0 (no leak) |")
    print(f"| NaN values in the dataset | {nan} | 0 |")
    qh = max(1, len(hz) // 4)
    print(f"| loop rate, first / last quarter of episodes [Hz] | {np.median(hz[:qh]):.1f} / "
          f"{np.median(hz[-qh:]):.1f} | steady (at equal load) |")  # fmt: skip
    if load is not None:
        print(f"| machine load average, first / last quarter | {np.median(load[:qh]):.1f} / "
              f"{np.median(load[-qh:]):.1f} | |")  # fmt: skip
    _plot(wall, rss, hz, out.with_suffix(".png"))
    print(f"series: {out}, plot: {out.with_suffix('.png')}")
    return 0 if max(rest, peak) <= 50 and nan == 0 else 1


def _plot(wall: np.ndarray, rss: np.ndarray, hz: np.ndarray, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a.plot(wall / 60, rss, "o-", ms=3)
    a.axhline(rss[0] + 50, color="r", ls="--", lw=1, label="episode 1 + 50 MB (target)")
    a.set_ylabel("collect RSS [MB]")
    a.legend(loc="lower right")
    b.plot(wall[1:] / 60, hz, "o-", ms=3)
    b.set_ylabel("loop rate [Hz]")
    b.set_xlabel("wall time [min]")
    fig.suptitle("soak: collect --task stack --source synthetic --cameras front,wrist")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
