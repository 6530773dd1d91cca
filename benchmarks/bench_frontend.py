"""The hand front-end on the real video (issue 13): MediaPipe full vs lite, plain Eq. 2 vs the
refitted hand (self-consistency), and the collect loop rate with and without the detector
thread.

    uv run python -m benchmarks.bench_frontend [--frames 300] [--loop] [--profile]

Full and lite run on the same frames, interleaved frame by frame (each its own VIDEO-mode
tracker), so the shared machine's load hits both alike. Self-consistency, since the video has
no ground truth: the rms reprojection error of the 3D hand that went into Eq. 2 (low by
construction for the refit, which is fitted to the 2D: a sanity check, not a result), and the
wrist jitter, the median second difference of the wrist position between frames (what a
constant-velocity motion does not explain). `--loop`: `collect` on the video, sequential
(`--no-detector-thread`) and concurrent, full and lite, loop rate as collect reports it.
`--profile`: collect's own loop (`collect.loop.run_episode` with the env, interface and recorder
that `collect` builds) on the video in this process, split per part: the wall time of each
call on the loop's thread, and the CPU time of every thread (from /proc), so the table shows
what each core does per recorded step.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import cv2
import numpy as np

from oat_teleop.sources import HandDetector
from oat_teleop.types import CameraIntrinsics
from oat_teleop.wrist import WristEstimator

_NAME = "human_hand_video.mp4"
_DIRS = [
    *([Path(os.environ["OAT_TEST_DATA"])] if os.environ.get("OAT_TEST_DATA") else []),
    Path(__file__).resolve().parents[1] / "tests" / "data",
    Path(__file__).resolve().parents[2] / "shared" / "data",
]  # where the tests look for their data (tests/conftest.py), in the same order
VIDEO = next((d / _NAME for d in _DIRS if (d / _NAME).is_file()), _DIRS[-1] / _NAME)


def detect(frames: int) -> tuple[dict, dict, tuple[int, int]]:
    if not VIDEO.is_file():
        raise SystemExit(
            f"bench_frontend: the real hand video {_NAME} is in none of "
            f"{[str(d) for d in _DIRS]}; put it there or set OAT_TEST_DATA to its folder"
        )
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


def _thread_cpu() -> dict[int, tuple[str, float]]:
    """{thread id: (its kernel name, user + system CPU [s])} of this process (Linux /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            stat = Path(f"/proc/self/task/{tid}/stat").read_text()
        except OSError:  # the thread ended meanwhile
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        out[int(tid)] = (
            stat[stat.index("(") + 1 : stat.rindex(")")],
            (int(fields[11]) + int(fields[12])) / tick,
        )
    return out


def _role(comm: str, python_threads: dict[int, threading.Thread], tid: int) -> str:
    """Which part of the loop a thread belongs to."""
    t = python_threads.get(tid)
    if t is threading.main_thread():
        return "main thread (pipeline, env.step, renders, add_frame)"
    if t is not None and t.name == "hand-detector":
        return "detector thread (read frame, to RGB, MediaPipe call)"
    if t is not None and type(t).__name__ == "_CameraEncoderThread":
        return "LeRobot encoder threads (frame -> PyAV, running stats)"
    if t is not None:
        return f"other Python thread ({t.name.split('_')[0]})"
    if comm.startswith("llvmpipe"):
        return "llvmpipe (Mesa rasteriser threads)"
    if comm.startswith("av:"):
        return "video decode (FFmpeg threads)"
    if comm.startswith(("drishti", "mediapipe")):
        return "MediaPipe graph threads"
    return "other native threads (codec workers, ...)"


def profile(model: str, detector_thread: bool, steps: int, vcodec: str = "libsvtav1") -> str:
    """collect's loop on the real video, per part: wall time on the loop's thread and CPU per
    recorded step of every thread (markdown)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from collect.loop import run_episode
    from collect.recorder import DatasetSpec, EpisodeRecorder, VideoEncoding
    from collect.session import make_env, make_oat_interface

    env = make_env("stack", "ur5e_2f85", ("front", "wrist"), None, max_steps=10 * steps)
    iface = make_oat_interface(
        env, f"video:{VIDEO}", hand_model=model, detector_thread=detector_thread
    )
    root = Path(tempfile.mkdtemp()) / "ds"
    rec = EpisodeRecorder(
        root, "local/profile", DatasetSpec.from_env(env, 30), video=VideoEncoding(vcodec)
    )
    u = env.unwrapped
    wall: dict[str, list[float]] = collections.defaultdict(list)

    def timed(obj: object, method: str, label: str) -> None:
        f = getattr(obj, method)

        def g(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                wall[label].append(time.perf_counter() - t0)

        setattr(obj, method, g)

    timed(iface.pipeline, "step", "OAT pipeline (wrist, retarget, filter)")
    timed(u.ik, "solve", "IK (mink)")
    timed(u, "render_camera", "render one camera (96x128)")
    timed(rec.dataset, "add_frame", "LeRobot add_frame (validate, queue to encoders)")
    try:
        cpu0, t0 = _thread_cpu(), time.perf_counter()
        out = run_episode(
            env, iface, 0, hold_steps=10**9, recorder=rec, max_steps=steps, timings=True
        )
        t1, cpu1 = time.perf_counter(), _thread_cpu()
        threads = {t.native_id: t for t in threading.enumerate() if t.native_id is not None}
        rec.save_episode()
    finally:
        rec.close()
        iface.close()
        env.close()
        shutil.rmtree(root.parent, ignore_errors=True)
    n, dt = out.steps, t1 - t0
    wall["interface.act (next hand frame + pipeline)"] = out.timings["interface"]
    wall["env.step (IK, physics, task, 2 renders)"] = out.timings["env.step"]
    wall["whole step"] = out.timings["loop"]
    roles: dict[str, float] = collections.defaultdict(float)
    for tid, (comm, c) in cpu1.items():
        roles[_role(comm, threads, tid)] += c - cpu0.get(tid, (comm, 0.0))[1]
    total = sum(roles.values())
    mode = "detector thread" if detector_thread else "sequential"
    lines = [
        f"{model} model, {mode}, {vcodec}: {n} steps in {dt:.1f} s = **{n / dt:.1f} Hz**; "
        f"CPU {1e3 * total / n:.1f} ms per step on {total / dt:.2f} of {os.cpu_count()} cores "
        f"(load {os.getloadavg()[0]:.1f})",
        "",
        "| on the loop's thread | median [ms] | mean [ms] |",
        "| --- | ---: | ---: |",
    ]
    per_step = {"render one camera (96x128)": 2}
    for k, v in wall.items():
        a = 1e3 * np.asarray(v)
        lines.append(
            f"| {k}{' (x2)' if k in per_step else ''} | {np.median(a):.2f} | {a.mean():.2f} |"
        )
    lines += ["", "| thread | CPU per step [ms] | cores |", "| --- | ---: | ---: |"]
    for k, c in sorted(roles.items(), key=lambda kv: -kv[1]):
        if c > 0.0:
            lines.append(f"| {k} | {1e3 * c / n:.1f} | {c / dt:.2f} |")
    lines.append(f"| **all** | **{1e3 * total / n:.1f}** | **{total / dt:.2f}** |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--loop", action="store_true")
    ap.add_argument("--profile", action="store_true", help="only the per-part loop profile")
    ap.add_argument("--model", choices=("full", "lite"), default="lite", help="for --profile")
    ap.add_argument("--vcodec", choices=("libsvtav1", "h264"), default="libsvtav1")
    ap.add_argument("--steps", type=int, default=300, help="loop steps for --profile")
    a = ap.parse_args()
    if a.profile:
        print(
            f"\n`uv run python -m benchmarks.bench_frontend --profile --model {a.model} "
            f"--vcodec {a.vcodec} --steps {a.steps}`\n"
        )
        for thread in (True, False):
            print(profile(a.model, thread, a.steps, a.vcodec) + "\n")
        return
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
