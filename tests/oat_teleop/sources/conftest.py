"""Session fixtures for the MediaPipe tests.

The real video goes through the detector once per test run: the first pytest worker to need it
records the detections in the replay format (a shared temp folder, under a file lock) and every
other worker (pytest-xdist) replays that file, which gives bit-identical frames.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray

from oat_teleop.sources import ReplaySource, VideoSource, record
from oat_teleop.types import HandFrame

VIDEO_STRIDE = 2  # every 2nd frame (15 Hz): the whole clip, half the CPU time on shared cores
KEYFRAMES = (0, 100, 200, 300, 400, 500, 600)  # raw images for the still-image tests


@dataclass
class VideoRun:
    """The detections of one pass over the real video (VIDEO mode, tracking, defaults)."""

    path: Path
    frames: list[HandFrame | None]
    indices: list[int]  # the video frame index of each item
    image_size: tuple[int, int]
    seconds: float  # wall time of the detection pass [s] (contaminated by other load)
    recording: Path  # the pass in the replay format


@pytest.fixture(scope="session")
def video_run(human_hand_video: Path, tmp_path_factory: pytest.TempPathFactory) -> VideoRun:
    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent  # common to all xdist workers of this run (and only this run)
    rec = shared / f"human_hand_video_stride{VIDEO_STRIDE}.jsonl"
    done = rec.with_suffix(".done.json")
    with open(shared / "human_hand_video.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            t0 = time.perf_counter()
            with VideoSource(human_hand_video, stride=VIDEO_STRIDE) as src:
                for _ in record(src, rec, source=f"video:{human_hand_video}"):
                    pass
                size = src.image_size
            done.write_text(json.dumps({"seconds": time.perf_counter() - t0, "size": size}))
        info = json.loads(done.read_text())
    with ReplaySource(rec) as src:
        frames = list(src)
    indices = [i * VIDEO_STRIDE for i in range(len(frames))]
    size = (int(info["size"][0]), int(info["size"][1]))
    return VideoRun(human_hand_video, frames, indices, size, float(info["seconds"]), rec)


@pytest.fixture(scope="session")
def keyframes(human_hand_video: Path) -> dict[int, NDArray]:
    """Video frame index -> (720, 1280, 3) uint8 RGB image, for `KEYFRAMES`."""
    cap = cv2.VideoCapture(str(human_hand_video))
    out: dict[int, NDArray] = {}
    for idx in range(max(KEYFRAMES) + 1):  # sequential: cheaper than seeking an H.264 file
        ok = cap.grab()
        if ok and idx in KEYFRAMES:
            ok, bgr = cap.retrieve()
            out[idx] = np.ascontiguousarray(bgr[:, :, ::-1])
        if not ok:
            raise RuntimeError(f"could not decode frame {idx} of {human_hand_video}")
    cap.release()
    return out
