"""Plain Eq. 2 vs the refitted hand (issue 13) on the realistic synthetic detector error model.

Independent images (palms tilted up to 63 deg, 0.35-0.7 m, 640x480 camera f = 500 px), each
through `ErrorModel()` (MediaPipe's measured figures); wrist error against ground truth.
`uv run python -m benchmarks.bench_refit [--images 300]`
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from mink.lie import SO3

from oat_teleop.hand_model import HandModel, grasp_pose
from oat_teleop.sources.synthetic import DetectorErrors, ErrorModel
from oat_teleop.types import CameraIntrinsics, HandFrame
from oat_teleop.wrist import WristEstimator

CAM = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
FACING = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--images", type=int, default=300)
    n = ap.parse_args().images
    rng = np.random.default_rng(0)
    rows = {
        "plain Eq. 2 (MediaPipe's 3D as given)": WristEstimator(CAM, beta2=0.0),
        "refit, operator's hand size known": WristEstimator(CAM, beta2=0.0, refit=True),
        "refit, hand size assumed 5 % too big": WristEstimator(
            CAM, beta2=0.0, refit=True, hand_scale=1.05
        ),
    }
    err = {k: [] for k in rows}
    ms = {k: [] for k in rows}
    for _ in range(n):
        z = rng.uniform(0.35, 0.7)
        pos = np.array([rng.uniform(-0.08, 0.08) * z, rng.uniform(-0.06, 0.06) * z, z])
        axis = rng.normal(size=3)
        rot = SO3.exp(axis / np.linalg.norm(axis) * rng.uniform(0, 1.1)).as_matrix() @ FACING
        kp = HandModel().keypoints(grasp_pose(rng.uniform(0, 1)), rot, pos)
        l2, l3 = DetectorErrors(ErrorModel(), rng).apply(kp, rot, CAM)
        frame = HandFrame(0.0, l2, l3, "right", 1.0, (640, 480))
        for k, est in rows.items():
            est.reset()
            t0 = time.perf_counter()
            w = est.estimate(frame)
            ms[k].append(1e3 * (time.perf_counter() - t0))
            err[k].append(np.linalg.norm(w.position - pos) if w.valid else np.inf)
    print(f"\n{n} images, `uv run python -m benchmarks.bench_refit --images {n}`\n")
    print("| wrist estimate | median [mm] | p90 [mm] | p95 [mm] | ms/frame (median) |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for k in rows:
        e = 1e3 * np.array(err[k])
        print(
            f"| {k} | {np.median(e):.1f} | {np.percentile(e, 90):.1f} | "
            f"{np.percentile(e, 95):.1f} | {np.median(ms[k]):.2f} |"
        )


if __name__ == "__main__":
    main()
