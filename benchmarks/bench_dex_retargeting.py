"""Our retargeting (Eq. 1) side by side with dex-retargeting 0.5.0 on the real hand video.

The same MediaPipe world landmarks of `../shared/data/human_hand_video.mp4` go, frame by frame
and interleaved (one frame to dex-retargeting, then the same frame to ours), to both methods
for the hands both have: Shadow, Allegro and LEAP (right hands). dex-retargeting runs in its own
virtual environment (`benchmarks/peers/setup_dex_retargeting.sh PATH/TO/dex-urdf`; its pins
clash with ours) as a worker process that times its own `retarget` call, so the pipe is not
counted; each side uses its own robot model (dex: dex-urdf's URDF and its shipped vector config,
`configs/teleop/<hand>_right.yml`; ours: `oat_envs.ROBOTS` and `configs/<robot>.yaml`) and its
own input convention (dex: its wrist frame + MANO axes; ours: the palm frame of
`oat_teleop.wrist.palm_rotation`, as the pipeline does).

One accuracy measure applied to both outputs: the mean fingertip-vector error (robot wrist ->
fingertip against the method's own scale x human wrist -> fingertip, in the method's own frame,
over the fingers dex-retargeting's config matches) and the thumb-index pinch distance error
(|robot thumb tip - index tip| against the human's, unscaled) [mm].

    bash benchmarks/peers/setup_dex_retargeting.sh PATH/TO/dex-urdf
    OMP_NUM_THREADS=1 uv run python -m benchmarks.bench_dex_retargeting \
        --out benchmarks/results/dex_retargeting.md
"""

from __future__ import annotations

import argparse
import subprocess
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_mediapipe import find_video, load_frames
from oat_teleop.retarget import load_config
from oat_teleop.sources import DetectorConfig, HandDetector
from oat_teleop.wrist import palm_rotation

PEERS = Path(__file__).resolve().parent / "peers"
VENV_PY = PEERS / ".venv-dex" / "bin" / "python"
URDF_DIR = PEERS / "dex_urdf"
#: our robot -> (dex-retargeting config, our fingertip sites in its config's finger order)
HANDS = {
    "ur5e_shadow": (
        "shadow_hand_right.yml",
        ("thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"),
    ),
    "ur5e_allegro": (
        "allegro_hand_right.yml",
        ("thumb_tip", "index_tip", "middle_tip", "ring_tip"),
    ),
    "ur5e_leap": ("leap_hand_right.yml", ("thumb_tip", "index_tip", "middle_tip", "ring_tip")),
}
TIP_LANDMARKS = {"thumb_tip": 4, "index_tip": 8, "middle_tip": 12, "ring_tip": 16, "little_tip": 20}


def landmarks(frames: int) -> list[np.ndarray]:
    """MediaPipe world landmarks (21, 3) of the frames with a right hand."""
    out = []
    with HandDetector(DetectorConfig()) as det:
        for i, img in enumerate(load_frames(find_video(), frames)):
            f = det.detect(img, t=i / 30.0)
            if f is not None and f.handedness == "right":
                out.append(np.asarray(f.landmarks_3d, dtype=np.float64))
    return out


def dex_config(name: str) -> Path:
    code = "import dex_retargeting, os; print(os.path.dirname(dex_retargeting.__file__))"
    out = subprocess.run([str(VENV_PY), "-c", code], capture_output=True, text=True, check=True)
    return Path(out.stdout.strip()) / "configs" / "teleop" / name


def run_hand(robot: str, lms: list[np.ndarray]) -> dict[str, np.ndarray]:
    from oat_envs.robots import ROBOTS  # benchmarks may use the envs; oat_teleop may not

    cfg_name, tips = HANDS[robot]
    spec = ROBOTS[robot]
    cfg = load_config(robot)
    ours = cfg.build(spec.hand_model(), spec.hand_ctrl_from_q)
    rrh = np.asarray(cfg.robot_R_human)
    worker = subprocess.Popen(
        [str(VENV_PY), str(PEERS / "dex_worker.py"), str(dex_config(cfg_name)), str(URDF_DIR)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE,
    )  # fmt: skip
    rows = {k: [] for k in ("dex_s", "dex_vec", "dex_pinch", "our_s", "our_vec", "our_pinch")}
    try:
        for lm in lms:
            worker.stdin.write(lm.tobytes())
            worker.stdin.flush()
            dt, vec, pinch = np.frombuffer(worker.stdout.read(24), dtype=np.float64)
            rows["dex_s"].append(dt)
            rows["dex_vec"].append(vec)
            rows["dex_pinch"].append(pinch)
            rot = palm_rotation(lm, "right")
            t0 = time.perf_counter()
            ours.retarget(lm, rot, "right")
            rows["our_s"].append(time.perf_counter() - t0)
            pos = ours.site_positions(ours.q)
            lv = (lm - lm[0]) @ (rot @ rrh.T)  # human landmarks in our robot hand axes
            err = [np.linalg.norm(pos[s] - cfg.alpha * lv[TIP_LANDMARKS[s]]) for s in tips]
            rows["our_vec"].append(float(np.mean(err)))
            d_robot = np.linalg.norm(pos["thumb_tip"] - pos["index_tip"])
            rows["our_pinch"].append(abs(d_robot - np.linalg.norm(lm[4] - lm[8])))
        worker.stdin.write(np.full((21, 3), np.nan).tobytes())
        worker.stdin.close()
    finally:
        worker.wait(timeout=60)
    return {k: np.asarray(v) for k, v in rows.items()}


def markdown_section(frames: int = 621) -> str:
    if not VENV_PY.is_file() or not URDF_DIR.is_dir():
        raise SystemExit(
            "dex-retargeting is not set up: run `bash benchmarks/peers/setup_dex_retargeting.sh "
            "PATH/TO/dex-urdf` first"
        )
    lms = landmarks(frames)
    lines = [
        f"### Retargeting side by side with dex-retargeting 0.5.0 ({len(lms)} video frames)",
        "",
        "| hand | ours median / p95 (ms) | dex-retargeting median / p95 (ms) | speed-up (median) "
        "| fingertip-vector error, ours / dex (mm) | pinch distance error, ours / dex (mm) |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for robot in HANDS:
        r = run_hand(robot, lms)
        om, op = 1e3 * np.median(r["our_s"]), 1e3 * np.percentile(r["our_s"], 95)
        dm, dp = 1e3 * np.median(r["dex_s"]), 1e3 * np.percentile(r["dex_s"], 95)
        lines.append(
            f"| {robot} / {HANDS[robot][0]} | {om:.3f} / {op:.3f} | {dm:.3f} / {dp:.3f} | "
            f"{dm / om:.1f}x | {1e3 * r['our_vec'].mean():.1f} / {1e3 * r['dex_vec'].mean():.1f} "
            f"| {1e3 * r['our_pinch'].mean():.1f} / {1e3 * r['dex_pinch'].mean():.1f} |"
        )
    lines += [
        "",
        "Interleaved per frame in one run; each side's time is its retarget call alone (the",
        "frame conversions and the pipe are outside). Errors are means over the frames; each",
        "method in its own frame, model and scale (ours: the config's alpha; dex: its",
        "scaling_factor). dex-retargeting's optimiser output is measured before its low-pass",
        "filter (`get_qpos()`), as ours is not filtered at this stage.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=621, help="video frames to use (621 = all)")
    ap.add_argument("--out", type=Path, help="also write the section here (report.py reads "
                    "benchmarks/results/dex_retargeting.md)")  # fmt: skip
    args = ap.parse_args()
    text = markdown_section(args.frames)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
