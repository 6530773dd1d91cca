"""How fast the wrist estimate drifts while a resting hand closes (the stabiliser's
`max_hold_speed` must sit above it), against the same hand at rest:

    MUJOCO_GL=egl uv run python -m benchmarks.grasp_drift [--closures 40] [--robot ur5e_2f85]

Per closure (one seed of the mild detector error model each): the synthetic hand rests open
for 1.7 s, closes over 0.5 s with its true wrist still, through the robot's real OAT pipeline
(estimator, One Euro filter, stabiliser); the peak of the stabiliser's own wrist speed (the
filtered estimate over its 5-frame window) while it closes, and before it at rest. Prints
one row per pipeline focal (the uncalibrated guess, the exact one) and the share of closures
whose drift passes a speed limit.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

REST, CLOSE, AFTER = 50, 15, 35  # frames at 30 Hz


def peaks(robot: str, exact: bool, closures: int) -> tuple[np.ndarray, np.ndarray]:
    """(peak wrist speed while closing, peak at rest) per closure [m/s]."""
    import oat_envs
    from collect.session import VIRTUAL_CAMERA, make_synthetic_operator, robot_pipeline
    from oat_teleop.sources.synthetic import ErrorModel
    from oat_teleop.types import CameraIntrinsics

    spec = oat_envs.ROBOTS[robot]
    k = (
        VIRTUAL_CAMERA
        if exact
        else CameraIntrinsics.default_guess(VIRTUAL_CAMERA.width, VIRTUAL_CAMERA.height)
    )
    closing, rest = [], []
    for seed in range(closures):
        op = make_synthetic_operator(
            VIRTUAL_CAMERA, "below", 2.5, seed=seed, errors=ErrorModel.mild()
        )
        pipe = robot_pipeline(spec, k, "below", 2.5)
        robot_pos, robot_rot = np.array([0.4, 0.0, 0.3]), np.eye(3)
        pipe.engage()
        op.engage(robot_pos, robot_rot)
        speed = []
        for t in range(REST + CLOSE + AFTER):
            op.command(robot_pos, robot_rot, float(np.clip((t - REST) / CLOSE, 0.0, 1.0)))
            frame = next(op)
            pipe.step(frame, (robot_pos, robot_rot))
            speed.append(pipe.stabilizer.wrist_speed if frame is not None else np.nan)
        s = np.asarray(speed)
        closing.append(np.nanmax(s[REST - 5 : REST + CLOSE + 15]))
        rest.append(np.nanmax(s[15 : REST - 5]))
    return np.asarray(closing), np.asarray(rest)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--closures", type=int, default=40)
    p.add_argument("--robot", default="ur5e_2f85")
    p.add_argument("--limit", type=float, nargs="+", default=[0.1, 0.25], help="[m/s]")
    a = p.parse_args(argv)
    if a.closures < 1:
        raise SystemExit("grasp_drift: --closures must be >= 1")
    head = " | ".join(f"closures above {v} m/s" for v in a.limit)
    cols = "closing: peak median / p90 / max [m/s] | at rest: peak median / max"
    print(f"| pipeline focal | {cols} | {head} |")
    print("| --- | ---: | ---: |" + " ---: |" * len(a.limit))
    for exact in (False, True):
        c, r = peaks(a.robot, exact, a.closures)
        share = " | ".join(f"{100 * np.mean(c > v):.0f} %" for v in a.limit)
        print(
            f"| {'exact' if exact else 'guess'} | {np.median(c):.3f} / {np.percentile(c, 90):.3f}"
            f" / {c.max():.3f} | {np.median(r):.3f} / {r.max():.3f} | {share} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
