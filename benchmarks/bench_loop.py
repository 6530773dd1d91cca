"""Whole-loop rates: frame -> command on the real video, and the headless `collect` loop.

    uv run python -m benchmarks.bench_loop [--frames 300]

1. Real video -> MediaPipe (VIDEO mode, native 1280x720) -> OAT pipeline (wrist, retarget,
   stabiliser, filter, mapping) -> TeleopCommand for ur5e_2f85: per-frame latency of each part
   and the loop rate, next to the paper's Table I loop row (17-31 ms).
2. The headless collect loop with the default cameras (front + wrist, 96x128): synthetic
   operator -> pipeline -> env.step (mink IK) -> render both cameras -> LeRobot add_frame.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

PAPER_LOOP_MS = "17-31"


def _ms(x: list[float]) -> str:
    a = np.asarray(x) * 1e3
    return f"{np.median(a):.1f} / {np.percentile(a, 95):.1f}"


def video_loop(frames: int = 300) -> str:
    import oat_envs
    from benchmarks.bench_mediapipe import find_video, load_frames
    from oat_teleop.pipeline import build_pipeline
    from oat_teleop.sources import DetectorConfig, HandDetector
    from oat_teleop.types import CameraIntrinsics

    images = load_frames(find_video(), frames)
    h, w = images[0].shape[:2]
    robot = oat_envs.ROBOTS["ur5e_2f85"]
    pipe = build_pipeline(
        CameraIntrinsics.default_guess(w, h),
        robot.hand_model(),
        robot.name,
        ctrl_from_q=robot.hand_ctrl_from_q,
    )
    pipe.engage()
    ee = (np.array([0.5, 0.0, 0.4]), np.eye(3))
    t_mp, t_pipe, t_loop = [], [], []
    with HandDetector(DetectorConfig()) as det:
        for i, img in enumerate(images):
            t0 = time.perf_counter()
            frame = det.detect(img, t=i / 30.0)
            t1 = time.perf_counter()
            pipe.step(frame, ee)
            t2 = time.perf_counter()
            if i >= 5:
                t_mp.append(t1 - t0)
                t_pipe.append(t2 - t1)
                t_loop.append(t2 - t0)
    hz = 1.0 / float(np.median(t_loop))
    return "\n".join(
        [
            "| stage (real video, 1280x720, ur5e_2f85) | median / p95 [ms] | paper [ms] |",
            "| --- | --- | --- |",
            f"| MediaPipe HandLandmarker (VIDEO mode) | {_ms(t_mp)} | 10-19 |",
            f"| OAT pipeline (wrist, retarget, stabiliser, mapping) | {_ms(t_pipe)} | 3.6-15.4 |",
            f"| whole loop, frame -> command | {_ms(t_loop)} ({hz:.0f} Hz) | {PAPER_LOOP_MS} |",
        ]
    )


def collect_loop(steps: int = 300) -> str:
    """`collect`'s own episode loop (`collect.loop.run_episode`), timed per part."""
    from collect.loop import run_episode
    from collect.recorder import DatasetSpec, EpisodeRecorder
    from collect.session import make_env, make_oat_interface

    env = make_env("stack", "ur5e_2f85", ("front", "wrist"), None)
    iface = make_oat_interface(env, "synthetic")
    root = Path(tempfile.mkdtemp()) / "ds"
    rec = EpisodeRecorder(root, "local/bench", DatasetSpec.from_env(env, 30))
    try:
        out = run_episode(env, iface, 0, hold_steps=10, recorder=rec, max_steps=steps, timings=True)
        rec.save_episode()
    finally:
        rec.close()
        env.close()
        shutil.rmtree(root.parent, ignore_errors=True)
    label = {"env.step": "env.step + 2 cameras"}
    dts = {label.get(k, k): v for k, v in out.timings.items()}
    hz = 1.0 / float(np.mean(dts["loop"]))
    rows = [f"| {k} | {_ms(v)} |" for k, v in dts.items()]
    return "\n".join(
        ["| collect loop part (stack, front+wrist 96x128) | median / p95 [ms] |", "| --- | --- |"]
        + rows
        + [f"| **sustained loop rate** | **{hz:.1f} Hz** (mean over {len(dts['loop'])} steps) |"]
    )


def markdown_section(frames: int = 300) -> str:
    from benchmarks.report import machine as read_machine

    machine = read_machine()
    return (
        "### Whole loop (Table I analogue)\n\n"
        f"`uv run python -m benchmarks.bench_loop --frames {frames}` ({machine})\n\n"
        + video_loop(frames)
        + "\n\n"
        + collect_loop(frames)
        + "\n"
    )


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=300)
    print(markdown_section(p.parse_args().frames))
