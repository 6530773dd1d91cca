"""MediaPipe HandLandmarker per-frame latency on the real video: our Table I analogue.

    uv run python -m benchmarks.bench_mediapipe [--frames N] [--video PATH] [--out FILE.md]

Times `HandDetector.detect` only (RGB conversion, the optional resize, MediaPipe, conversion to
a HandFrame); frames are decoded beforehand. VIDEO mode tracks between frames (the default for
streams), IMAGE mode runs palm detection on every frame (stills). 1280x720 is the native size
and the default (`detect_width=None`); 640x360 is `detect_width=640`, the detector's downscale
(landmarks still in native pixels). `num_hands=2` is the default (so the configured hand can be
picked when both are in view); with 2, MediaPipe keeps running palm detection while it tracks
only one hand, so `num_hands=1` is the fast setting when one hand is ever in view.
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
    num_hands: int
    median_ms: float
    p95_ms: float
    detected: float  # fraction of frames with the hand


def measure(frames: Sequence[np.ndarray], config: DetectorConfig, warmup: int = 5) -> Row:
    """Per-frame latency of `config` over `frames` (the first `warmup` calls not counted)."""
    times, hits = [], 0
    with HandDetector(config) as det:
        for i, img in enumerate(frames):
            t0 = time.perf_counter()
            f = det.detect(img, t=i / 30.0)
            dt = time.perf_counter() - t0
            hits += f is not None
            if i >= warmup:
                times.append(dt)
    h, w = frames[0].shape[:2]
    if config.detect_width and config.detect_width < w:
        w, h = config.detect_width, round(h * config.detect_width / w)
    ms = np.array(times) * 1000.0
    return Row(
        config.mode.upper(),
        f"{w}x{h}",
        config.num_hands,
        float(np.median(ms)),
        float(np.percentile(ms, 95)),
        hits / len(frames),
    )


CONFIGS = (
    DetectorConfig(mode="video"),
    DetectorConfig(mode="video", detect_width=640),
    DetectorConfig(mode="video", num_hands=1),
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
        "| setting | mode | detector input | num_hands | median [ms] | p95 [ms] | rate [Hz] "
        "| hand found |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c, r in zip(CONFIGS, rows, strict=True):
        default = " (default)" if c == DetectorConfig() else ""
        lines.append(
            f"| ours{default} | {r.mode} | {r.size} | {r.num_hands} | {r.median_ms:.1f} | "
            f"{r.p95_ms:.1f} | {1000.0 / r.median_ms:.0f} | {r.detected:.0%} |"
        )
    video, video640, one = rows[0], rows[1], rows[2]
    lines += [
        f"| paper Table I (MediaPipe row) | - | - | - | {PAPER_MEDIAPIPE_MS} | - | 53-100 | - |",
        "",
        "Default: VIDEO mode at the native 1280x720, num_hands=2 (so the configured hand can be "
        f"picked when both are in view). Here, downscaling to 640x360 changes the VIDEO median by "
        f"{_pct(video640.median_ms, video.median_ms)} and num_hands=1 (no palm detection while "
        f"a hand is tracked) by {_pct(one.median_ms, video.median_ms)}. The paper's figures are "
        "from GPU laptops/desktops; ours come from CPUs shared with other jobs: upper bounds.",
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
