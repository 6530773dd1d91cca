"""Session fixtures for the MediaPipe tests: the real video is run through the detector once."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from oat_teleop.sources import open_source
from oat_teleop.types import HandFrame

VIDEO_STRIDE = 2  # every 2nd frame (15 Hz): the whole clip, half the CPU time on shared cores
KEYFRAMES = (0, 100, 200, 300, 400, 500, 600)  # raw images kept for the still-image tests


@dataclass
class VideoRun:
    """The detections of one pass over the real video (VIDEO mode, tracking)."""

    path: Path
    frames: list[HandFrame | None]
    indices: list[int]  # the video frame index of each item
    image_size: tuple[int, int]
    keyframes: dict[int, NDArray] = field(default_factory=dict)  # index -> (H, W, 3) RGB
    seconds: float = 0.0


@pytest.fixture(scope="session")
def video_run(human_hand_video: Path) -> VideoRun:
    frames: list[HandFrame | None] = []
    indices: list[int] = []
    keyframes: dict[int, NDArray] = {}
    t0 = time.perf_counter()
    with open_source(f"video:{human_hand_video}", stride=VIDEO_STRIDE) as src:
        for i, item in enumerate(src):
            idx = i * VIDEO_STRIDE
            frames.append(item)
            indices.append(idx)
            if idx in KEYFRAMES:
                keyframes[idx] = np.array(src.last_image)
        size = src.image_size
    assert size is not None
    return VideoRun(human_hand_video, frames, indices, size, keyframes, time.perf_counter() - t0)
