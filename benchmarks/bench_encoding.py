"""The cost of recording the cameras (issue 13): LeRobot's streaming encoder per codec setting
and image size, on frames the env renders while the synthetic operator works.

    MUJOCO_GL=egl uv run python -m benchmarks.bench_encoding [--frames 150] [--sizes 96x128,240x320]

Per setting: the CPU of the whole process per camera frame while LeRobot's
`StreamingVideoEncoder` (the one `EpisodeRecorder` uses) encodes the frames fed at 60 Hz, which
includes its per-frame running statistics; the bytes per frame of the mp4; the PSNR of the
decoded video against the rendered frames; PyAV's decode time per frame (what a training data
loader pays).
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

SETTINGS = {
    "AV1 (libsvtav1), codec's threads (LeRobot's and collect's default)": ("libsvtav1", None),
    "AV1 (libsvtav1), 1 thread": ("libsvtav1", 1),
    "h264 (libx264), 1 thread": ("h264", 1),
}


def render_frames(size: tuple[int, int], n: int) -> np.ndarray:
    """(n, h, w, 3) front-camera frames of the stack task with the synthetic operator at work."""
    from collect.loop import run_episode
    from collect.session import make_env, make_oat_interface

    env = make_env("stack", "ur5e_2f85", ("front",), size)
    frames: list[np.ndarray] = []

    class Sink:
        def add_frame(self, obs, *_):
            frames.append(obs["pixels"]["front"])

    try:
        run_episode(env, make_oat_interface(env, "synthetic"), 0, hold_steps=10**9,
                    recorder=Sink(), max_steps=n)  # fmt: skip
    finally:
        env.close()
    return np.stack(frames)


def encode(
    frames: np.ndarray, vcodec: str, threads: int | None
) -> tuple[float, float, float, float]:
    """(CPU ms per frame, bytes per frame, PSNR [dB], decode ms per frame)."""
    import av
    from lerobot.datasets.video_utils import StreamingVideoEncoder

    from collect.recorder import VideoEncoding

    tmp = Path(tempfile.mkdtemp())
    enc = StreamingVideoEncoder(30, rgb_encoder=VideoEncoding(vcodec).rgb_encoder(),
                                encoder_threads=threads)  # fmt: skip
    key = "observation.images.front"
    try:
        c0 = time.process_time()
        enc.start_episode([key], tmp)
        for f in frames:
            enc.feed_frame(key, f)
            time.sleep(1 / 60)
        path, _ = enc.finish_episode()[key]
        cpu = 1e3 * (time.process_time() - c0) / len(frames)
        size = path.stat().st_size / len(frames)
        d0 = time.process_time()
        with av.open(str(path)) as c:
            out = np.stack([fr.to_ndarray(format="rgb24") for fr in c.decode(video=0)])
        dec = 1e3 * (time.process_time() - d0) / len(out)
        mse = np.mean((out.astype(float) - frames[: len(out)].astype(float)) ** 2)
        return cpu, size, 10 * np.log10(255**2 / mse), dec
    finally:
        enc.close()
        shutil.rmtree(tmp, ignore_errors=True)


def main() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--sizes", default="96x128,240x320", help="HxW camera sizes")
    a = ap.parse_args()
    sizes = [tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")]
    print(f"\n`MUJOCO_GL=egl uv run python -m benchmarks.bench_encoding --frames {a.frames} "
          f"--sizes {a.sizes}` (load {os.getloadavg()[0]:.1f})\n")  # fmt: skip
    print(
        "| camera HxW | encoder | CPU per frame [ms] | bytes per frame | PSNR [dB] | decode [ms] |"
    )
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for h, w in sizes:
        frames = render_frames((h, w), a.frames)
        for name, (vcodec, threads) in SETTINGS.items():
            cpu, size, psnr, dec = encode(frames, vcodec, threads)
            print(f"| {h}x{w} | {name} | {cpu:.2f} | {size:.0f} | {psnr:.1f} | {dec:.2f} |",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
