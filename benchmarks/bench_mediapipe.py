"""MediaPipe HandLandmarker per-frame latency on the real video: our Table I analogue.

    uv run python -m benchmarks.bench_mediapipe [--frames N] [--video PATH] [--out FILE.md]

Times `HandDetector.detect` only (RGB conversion, the optional resize, MediaPipe, conversion to
a HandFrame); frames are decoded beforehand. VIDEO mode tracks between frames (the default for
streams), IMAGE mode runs palm detection on every frame (stills). 1280x720 is the native size
and the default (`detect_width=None`); 640x360 is `detect_width=640`, the detector's downscale
(landmarks still in native pixels). `num_hands=2` is the default (so the configured hand can be
picked when both are in view). MediaPipe keeps running palm detection while it tracks fewer
hands than it looks for, so in the stream modes the detector tracks with a 1-hand graph until
another hand is reported (`single_hand_tracking=True`, the default); the
`single_hand_tracking=False` row always uses the 2-hand graph.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from oat_teleop.sources import DetectorConfig, HandDetector

REPO = Path(__file__).resolve().parents[1]
PAPER_MEDIAPIPE_MS = "10-19"  # paper Table I, MediaPipe row (laptops A/B 19/18, desktops 16/10)


def find_video(path: str | None = None) -> Path:
    """The real hand video: `path`, else `$OAT_TEST_DATA/`, else `<repo>/../shared/data/`."""
    cands = [Path(path)] if path else []
    if os.environ.get("OAT_TEST_DATA"):
        cands.append(Path(os.environ["OAT_TEST_DATA"]) / "human_hand_video.mp4")
    cands.append(REPO.parent / "shared" / "data" / "human_hand_video.mp4")
    for c in cands:
        if c.is_file():
            return c
    raise FileNotFoundError(f"human_hand_video.mp4 not found in {[str(c) for c in cands]}")


def load_frames(video: Path, n: int) -> list[np.ndarray]:
    """The first `n` frames of `video` as (H, W, 3) uint8 RGB."""
    cap = cv2.VideoCapture(str(video))
    frames = []
    while len(frames) < n:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(np.ascontiguousarray(bgr[:, :, ::-1]))
    cap.release()
    if not frames:
        raise RuntimeError(f"no frame decoded from {video}")
    return frames


@dataclass(frozen=True)
class Row:
    mode: str
    size: str
    graph: str  # the MediaPipe graph(s) used: "1-hand", "2-hand", "1/2-hand"
    median_ms: float
    p95_ms: float
    cpu_ms: float  # median process CPU time per frame, all threads (less load-sensitive)
    detected: float  # fraction of frames with the hand


def measure(frames: Sequence[np.ndarray], config: DetectorConfig, warmup: int = 5) -> Row:
    """Per-frame latency of `config` over `frames` (the first `warmup` calls not counted)."""
    times, cpu, hits, graphs = [], [], 0, set()
    with HandDetector(config) as det:
        for i, img in enumerate(frames):
            t0, c0 = time.perf_counter(), time.process_time()
            f = det.detect(img, t=i / 30.0)
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            hits += f is not None
            graphs.add(det.active_hands)
            if i >= warmup:
                times.append(dt)
                cpu.append(dc)
    h, w = frames[0].shape[:2]
    if config.detect_width and config.detect_width < w:
        w, h = config.detect_width, round(h * config.detect_width / w)
    ms = np.array(times) * 1000.0
    return Row(
        config.mode.upper(),
        f"{w}x{h}",
        "/".join(str(g) for g in sorted(graphs)) + "-hand",
        float(np.median(ms)),
        float(np.percentile(ms, 95)),
        float(np.median(cpu) * 1000.0),
        hits / len(frames),
    )


CONFIGS = (
    DetectorConfig(mode="video"),
    DetectorConfig(mode="video", detect_width=640),
    DetectorConfig(mode="video", single_hand_tracking=False),
    DetectorConfig(mode="live_stream"),
    DetectorConfig(mode="image"),
    DetectorConfig(mode="image", detect_width=640),
)


def _pct(a: float, b: float) -> str:
    return f"{(a - b) / b:+.0%}"


def markdown_section(frames: int = 300, video: str | None = None) -> str:
    """Run the benchmark and return its markdown section (a heading, the table, notes)."""
    path = find_video(video)
    imgs = load_frames(path, frames)
    rows = [measure(imgs, c) for c in CONFIGS]
    lines = [
        "## MediaPipe per-frame latency (Table I analogue)",
        "",
        f"`{path.name}`, first {len(imgs)} frames (1280x720 native), "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores, no GPU; "
        "`uv run python -m benchmarks.bench_mediapipe`.",
        "",
        "| setting | mode | detector input | graph | median [ms] | p95 [ms] | rate [Hz] "
        "| CPU [ms] | hand found |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c, r in zip(CONFIGS, rows, strict=True):
        name = "ours (default)" if c == DetectorConfig() else "ours"
        if not c.single_hand_tracking:
            name += ", single_hand_tracking=False"
        lines.append(
            f"| {name} | {r.mode} | {r.size} | {r.graph} | {r.median_ms:.1f} | "
            f"{r.p95_ms:.1f} | {1000.0 / r.median_ms:.0f} | {r.cpu_ms:.1f} | {r.detected:.0%} |"
        )
    video, video640, two = rows[0], rows[1], rows[2]
    lines += [
        f"| paper Table I (MediaPipe row) | - | - | - | {PAPER_MEDIAPIPE_MS} | - | 53-100 | - "
        "| - |",
        "",
        "Default: VIDEO mode at the native 1280x720, num_hands=2, tracked with the 1-hand graph "
        "while no other hand is seen. In CPU time per frame (robust to the other jobs on this "
        "machine), downscaling to 640x360 changes the default by "
        f"{_pct(video640.cpu_ms, video.cpu_ms)} and always using the 2-hand graph (palm "
        f"detection on every frame) by {_pct(two.cpu_ms, video.cpu_ms)}. The paper's figures "
        "are from GPU laptops/desktops; our wall times come from CPUs shared with other jobs "
        "(upper bounds). CPU [ms]: process CPU time per frame, all of MediaPipe's threads, median.",
        "",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300, help="frames per setting (<= 621)")
    ap.add_argument("--video", help="the hand video (default: the shared test data)")
    ap.add_argument("--out", help="also write the markdown section to this file")
    args = ap.parse_args(argv)
    md = markdown_section(args.frames, args.video)
    print(md)
    if args.out:
        Path(args.out).write_text(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
