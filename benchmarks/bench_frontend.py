"""The hand front-end on the real video (issue 13): MediaPipe full vs lite, plain Eq. 2 vs the
refitted hand (self-consistency), and the collect loop rate with and without the detector
thread.

    uv run python -m benchmarks.bench_frontend [--frames 300] [--loop]

Full and lite run on the same frames, interleaved frame by frame (each its own VIDEO-mode
tracker), so the shared machine's load hits both alike. Self-consistency, since the video has
no ground truth: the rms reprojection error of the 3D hand that went into Eq. 2 (low by
construction for the refit, which is fitted to the 2D: a sanity check, not a result), and the
wrist jitter, the median second difference of the wrist position between frames (what a
constant-velocity motion does not explain). `--loop`: `collect` on the video, sequential
(`--no-detector-thread`) and concurrent, full and lite, loop rate as collect reports it.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from oat_teleop.sources import HandDetector
from oat_teleop.types import CameraIntrinsics
from oat_teleop.wrist import WristEstimator

VIDEO = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "human_hand_video.mp4"


def detect(frames: int) -> tuple[dict, dict, tuple[int, int]]:
    cap = cv2.VideoCapture(str(VIDEO))
    dets = {m: HandDetector(mode="video", model=m) for m in ("full", "lite")}
    out = {m: [] for m in dets}
    ms = {m: [] for m in dets}
    size = (0, 0)
    for i in range(frames):
        ok, bgr = cap.read()
        if not ok:
            break
        rgb = np.ascontiguousarray(bgr[:, :, ::-1])
        size = (rgb.shape[1], rgb.shape[0])
        order = ("full", "lite") if i % 2 == 0 else ("lite", "full")
        for m in order:
            t0 = time.perf_counter()
            out[m].append(dets[m].detect(rgb, t=i / 30.0))
            ms[m].append(1e3 * (time.perf_counter() - t0))
    cap.release()
    for d in dets.values():
        d.close()
    return out, ms, size


def consistency(frames: list, k: CameraIntrinsics, refit: bool) -> tuple[float, float, float]:
    """(median reprojection rms [px], median jitter [mm], median ms/frame) of the wrist."""
    est = WristEstimator(k, refit=refit)
    pos, rms, ms = [], [], []
    for f in frames:
        if f is None:
            pos.append(None)
            continue
        t0 = time.perf_counter()
        w = est.estimate(f)
        ms.append(1e3 * (time.perf_counter() - t0))
        pos.append(w.position if w.valid else None)
        if w.valid:
            rms.append(est.last_solution.rms_px)
    acc = [
        np.linalg.norm(pos[i + 1] - 2 * pos[i] + pos[i - 1])
        for i in range(1, len(pos) - 1)
        if all(p is not None for p in pos[i - 1 : i + 2])
    ]
    return float(np.median(rms)), 1e3 * float(np.median(acc)), float(np.median(ms))


def loop_rates() -> list[tuple[str, str, float]]:
    rows = []
    for model in ("full", "lite"):
        for thread in ("--no-detector-thread", "--detector-thread"):
            root = Path("/tmp") / f"oat_bench_frontend_{model}{thread}"
            subprocess.run(["rm", "-rf", str(root)], check=False)
            cmd = [
                sys.executable, "-m", "collect", "--task", "stack", "--source", f"video:{VIDEO}",
                "--episodes", "1", "--max-attempts", "1", "--view", "none", "--quiet",
                "--root", str(root), "--hand-model", model, thread,
            ]  # fmt: skip
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
            m = re.search(r"loop ([0-9.]+) Hz", r.stderr)
            rows.append((model, thread.strip("-"), float(m.group(1)) if m else float("nan")))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--loop", action="store_true")
    a = ap.parse_args()
    out, ms, size = detect(a.frames)
    k = CameraIntrinsics.default_guess(*size)
    n = len(out["full"])
    print(
        f"\n`uv run python -m benchmarks.bench_frontend --frames {a.frames}` ({n} frames, {size})\n"
    )
    print("| model | MediaPipe median [ms] | p95 [ms] | hand found | wrist px vs full (median) |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for m in ("full", "lite"):
        found = sum(f is not None for f in out[m]) / n
        both = [
            np.linalg.norm(a.landmarks_2d - b.landmarks_2d, axis=1).mean()
            for a, b in zip(out[m], out["full"], strict=True)
            if a is not None and b is not None
        ]
        print(
            f"| {m} | {np.median(ms[m]):.1f} | {np.percentile(ms[m], 95):.1f} | {found:.0%} "
            f"| {np.median(both):.1f} |"
        )
    print("\n| model | wrist | reprojection rms [px] | jitter [mm] | wrist stage [ms] |")
    print("| --- | --- | ---: | ---: | ---: |")
    for m in ("full", "lite"):
        for refit in (False, True):
            rms, jit, t = consistency(out[m], k, refit)
            name = "refit + Eq. 2" if refit else "Eq. 2"
            print(f"| {m} | {name} | {rms:.1f} | {jit:.1f} | {t:.2f} |")
    if a.loop:
        print("\n| model | detector | collect loop [Hz] |")
        print("| --- | --- | ---: |")
        for model, thread, hz in loop_rates():
            print(f"| {model} | {thread} | {hz:.1f} |")


if __name__ == "__main__":
    main()
