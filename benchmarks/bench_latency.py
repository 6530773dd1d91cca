"""Per-frame latency of wrist estimation (Eq. 2) and hand retargeting (Eq. 1): paper Table I.

    uv run python -m benchmarks.bench_latency [--frames N] [--out FILE.md]

Each of our solvers runs against a general-purpose scipy reference that solves the *same*
objective from the same start in the same run (wrist: `least_squares` with the L2 loss and the
beta2 term as extra residuals, compared with our estimator in L2 mode; retargeting:
`least_squares` with bounds, residuals [sqrt(w) e_i, sqrt(beta) (q - q_prev)], FK and Jacobians
from the same MuJoCo calls, evaluated once per point). Both stop at the same tolerances. The
optima are checked to agree, and the table prints the speed ratio.
Inputs: a synthetic hand moving and grasping at 30 fps with detector-like noise (0.5 px, 1.5 mm).
Robot hands: `oat_envs.ROBOTS`.
Timings are wall-clock on a shared machine: treat them as indicative.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable, Sequence

import numpy as np
from mink.lie import SO3
from scipy.optimize import least_squares

from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
from oat_teleop.retarget import HandRetargeter, load_config
from oat_teleop.types import CameraIntrinsics, HandFrame
from oat_teleop.wrist import WristEstimator

CAMERA = CameraIntrinsics(796.0, 796.0, 320.0, 240.0, 640, 480)
FACING = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
ROBOT_FOR = {
    "parallel_gripper": "ur5e_2f85",
    "three_finger": "jaco_three_finger",
    "five_finger": "ur5e_shadow",
}
PAPER_RETARGET_MS = "1.5-2.4"  # Table I, hand retargeting (desktops 1.5, laptops 2.3/2.4)
PAPER_WRIST_MS = "6.1-13"  # Table I, wrist retargeting (desktops 6.1, laptops 13)
#: the project's per-frame targets on a 2-core CPU (median), issue 3
TARGET_MS = {"wrist": 0.2, "parallel_gripper": 0.5, "five_finger": 1.0}


def _target(key: str) -> str:
    return f"<= {TARGET_MS[key]:g}" if key in TARGET_MS else "-"


def sequence(n: int, seed: int = 0) -> list[HandFrame]:
    """A hand that moves (10 cm circles, turning) and opens/closes, with detector noise."""
    rng = np.random.default_rng(seed)
    model = HandModel("right")
    frames = []
    for k in range(n):
        t = k / 30.0
        pos = np.array([0.1 * np.cos(t), 0.05 * np.sin(t), 0.55 + 0.05 * np.sin(0.7 * t)])
        rot = SO3.exp(np.array([0.3 * np.sin(0.5 * t), 0.2 * np.cos(0.3 * t), 0.0])).as_matrix()
        closure = 0.5 - 0.5 * np.cos(1.3 * t)
        kp = model.keypoints(grasp_pose(closure), rot @ FACING, pos)
        f = hand_frame_from_keypoints(kp, CAMERA, "right", t=t)
        l3 = f.landmarks_3d + rng.normal(scale=0.0015, size=(21, 3))
        l2 = f.landmarks_2d + rng.normal(scale=0.5, size=(21, 2))
        frames.append(HandFrame(t, l2, l3 - l3[0], "right", 1.0, f.image_size))
    return frames


def stats_ms(times: Sequence[float]) -> tuple[float, float]:
    a = np.asarray(times) * 1e3
    return float(np.median(a)), float(np.percentile(a, 95))


# ---------------------------------------------------------------------- wrist
def scipy_wrist(est: WristEstimator, frame: HandFrame, p_prev: np.ndarray | None, x0: np.ndarray):
    k = est.intrinsics
    l2, l3 = frame.landmarks_2d, frame.landmarks_3d
    sb = np.sqrt(est.beta2) if p_prev is not None else 0.0
    pp = p_prev if p_prev is not None else np.zeros(3)

    def res(p: np.ndarray) -> np.ndarray:
        x = l3 + p
        uv = np.stack([k.fx * x[:, 0] / x[:, 2] + k.cx, k.fy * x[:, 1] / x[:, 2] + k.cy], 1)
        return np.concatenate([(uv - l2).reshape(-1), sb * (p - pp)])

    # Our tolerance: a step shorter than `est.tolerance` [m]; scipy's xtol is relative to |p|.
    xtol = est.tolerance / max(float(np.linalg.norm(x0)), 1e-3)
    return least_squares(res, x0, method="lm", xtol=xtol).x


def wrist_rows(frames: Sequence[HandFrame]) -> list[str]:
    rows = []
    for loss in ("l2", "huber"):
        est = WristEstimator(CAMERA, loss=loss)
        times, ref_times, diffs, cpu, ref_cpu = [], [], [], [], []
        for f in frames:
            p_prev = est._prev_position
            c0, t0 = time.process_time(), time.perf_counter()
            w = est.estimate(f)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            if loss == "l2":  # the same objective for scipy, from the paper's 0.5 m start
                x0 = p_prev if p_prev is not None else np.array([0.0, 0.0, 0.5])
                c0, t0 = time.process_time(), time.perf_counter()
                p_ref = scipy_wrist(est, f, p_prev, x0)
                ref_times.append(time.perf_counter() - t0)
                ref_cpu.append(time.process_time() - c0)
                diffs.append(float(np.linalg.norm(w.position - p_ref)))
        med, p95 = stats_ms(times)
        cmed = stats_ms(cpu)[0]
        if loss == "l2":
            rmed, rp95 = stats_ms(ref_times)
            rcmed = stats_ms(ref_cpu)[0]
            agree = f"max |dp| {max(diffs):.1e} m"
            rows.append(
                f"| Wrist (Eq. 2 + rotation), L2 loss | {med:.3f} | {p95:.3f} | {cmed:.3f} | "
                f"{rmed:.3f} | {rp95:.3f} | {rcmed:.3f} | {rcmed / cmed:.1f}x | {agree} | "
                f"{_target('wrist')} | "
                f"{PAPER_WRIST_MS} |"
            )
        else:
            rows.append(
                f"| Wrist (Eq. 2 + rotation), Huber loss (default) | {med:.3f} | {p95:.3f} | "
                f"{cmed:.3f} | - | - | - | - | - | {_target('wrist')} | {PAPER_WRIST_MS} |"
            )
    return rows


# ---------------------------------------------------------------------- retargeting
def hand_models() -> dict[str, tuple[str, object, Callable | None]]:
    from oat_envs.robots import ROBOTS  # benchmarks may use the envs; oat_teleop may not

    out = {}
    for name, spec in ROBOTS.items():  # every robot, each with its own config
        out[name] = (spec.end_effector, spec.hand_model(), spec.hand_ctrl_from_q)
    return out


def scipy_retarget(rt: HandRetargeter, lm_hand: np.ndarray, q_prev: np.ndarray):
    tv, td = rt.targets(lm_hand)
    tvw = tv.reshape(-1) * rt._sqrt_wv
    sb = np.sqrt(rt.config.beta)
    lo = np.where(np.isfinite(rt.lower), rt.lower, -1e6)
    hi = np.where(np.isfinite(rt.upper), rt.upper, 1e6)

    reg = sb * np.eye(rt.nq)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def evaluate(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # One FK + Jacobian per distinct q, as our solver does: scipy asks for fun and jac at
        # the same point, and evaluating the kinematics twice would charge it double work.
        key = q.tobytes()
        if key not in cache:
            cache.clear()
            e, j = rt._residual(q, tvw, td)
            cache[key] = (np.concatenate([e, sb * (q - q_prev)]), np.vstack([j, reg]))
        return cache[key]

    x0 = np.clip(q_prev, lo, hi)
    # Our stopping rule at the same tolerances: a step below `tolerance` (rad, per joint; scipy's
    # xtol is relative to |q|, ~1 rad here) or a relative cost decrease below `cost_tolerance`.
    cfg = rt.config
    sol = least_squares(
        lambda q: evaluate(q)[0],
        x0,
        jac=lambda q: evaluate(q)[1],
        bounds=(lo, hi),
        method="trf",
        xtol=cfg.tolerance,
        ftol=cfg.cost_tolerance,
    )
    r = evaluate(sol.x)[0]
    return sol.x, float(r @ r)


def retarget_rows(frames: Sequence[HandFrame]) -> list[str]:
    rows = []
    rot_est = WristEstimator(CAMERA)
    rotations = [rot_est.estimate(f).rotation for f in frames]
    for robot, (ee, model, ctrl_map) in hand_models().items():
        rt = load_config(robot).build(model, ctrl_map)
        times, ref_times, rel, cpu, ref_cpu = [], [], [], [], []
        for f, r in zip(frames, rotations, strict=True):
            q_prev = rt.q.copy()
            c0, t0 = time.process_time(), time.perf_counter()
            rt.retarget(f.landmarks_3d, r, "right")
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            lm_hand = f.landmarks_3d @ r
            c0, t0 = time.process_time(), time.perf_counter()
            _, cost_ref = scipy_retarget(rt, lm_hand, q_prev)
            ref_times.append(time.perf_counter() - t0)
            ref_cpu.append(time.process_time() - c0)
            cost = rt.stats.last_cost
            rel.append((cost - cost_ref) / max(cost_ref, 1e-12))
        med, p95 = stats_ms(times)
        cmed = stats_ms(cpu)[0]
        rmed, rp95 = stats_ms(ref_times)
        rcmed = stats_ms(ref_cpu)[0]
        rel = np.asarray(rel)
        agree = (
            f"cost within 1e-3 rel. in {100 * np.mean(rel < 1e-3):.0f} % of frames "
            f"(worst {rel.max():+.1e}); {rt.stats.failures} failed solves"
        )
        rows.append(
            f"| Retargeting (Eq. 1), {ee} ({robot}, {model.nq} joints) | {med:.3f} | {p95:.3f} "
            f"| {cmed:.3f} "
            f"| {rmed:.3f} | {rp95:.3f} | {rcmed:.3f} | {rcmed / cmed:.1f}x | {agree} "
            f"| {_target(ee)} "
            f"| {PAPER_RETARGET_MS} |"
        )
    return rows


def _tolerances(robot: str) -> str:
    cfg = load_config(robot)
    return f"{robot}: {cfg.tolerance:g} rad and {cfg.cost_tolerance:g}"


def markdown_section(frames: int = 300) -> str:
    """Run the benchmark and return its markdown section (a heading, the table, notes)."""
    seq = sequence(frames)
    rows = wrist_rows(seq) + retarget_rows(seq)
    cpu = platform.processor() or platform.machine()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = [
        "## Per-frame latency of the OAT solvers (paper Table I)",
        "",
        f"{frames} frames of a moving, grasping synthetic hand; `python -m benchmarks."
        f"bench_latency`; {os.cpu_count()} CPU(s), {cpu}, Python {platform.python_version()}, "
        f"load average {load} at the end of the run (the machine is shared with other work: "
        "treat the numbers as indicative).",
        "",
        "| Stage | Ours median (ms) | Ours p95 (ms) | Ours CPU-time median (ms) "
        "| scipy median (ms) | scipy p95 (ms) | scipy CPU-time median (ms) "
        "| Speed-up (CPU time) | Optima agree | Target (ms) | Paper (ms) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
        "Notes. Wall-clock columns include waiting for a CPU under load; the CPU-time column "
        "(this process only) is closer to an unloaded machine. Speed-up = scipy CPU-time median "
        "/ ours CPU-time median, interleaved frame by frame in one run (wall-clock ratios swing "
        "with the other jobs on a shared machine). "
        "Wrist: ours = closed-form linear initialisation + "
        "Gauss-Newton (IRLS for the robust loss; plain-float loops, nine sums per pass) + "
        "palm-plane rotation; scipy = `least_squares(method='lm')` from the "
        "previous position (or the paper's 0.5 m start) on the same L2 objective. Retargeting: "
        "ours = bounded Levenberg-Marquardt with active-set pinning (masked re-solves), "
        "warm-started, the kinematics at the warm start reused from the previous frame, site "
        "Jacobians from the joint axes and anchors after `mj_kinematics` (equal to "
        "`mj_jacSite`, tested), stopping when the next Gauss-Newton step is below the "
        "tolerance (the Levenberg-Marquardt damping carried over from the last frame); scipy = "
        "`least_squares(method='trf', bounds)` from the same warm start with the same "
        "residuals, FK and Jacobians, at each robot config's tolerances (xtol = its step "
        "tolerance, ftol = its relative cost decrease, e.g. "
        f"{_tolerances('ur5e_shadow')}; wrist: xtol = 1e-6 m / |p|) and with one FK + "
        "Jacobian evaluation per distinct point (cached between scipy's fun and jac calls, as "
        "ours reuses its kinematics), so both do the same work per iteration. "
        "Our retargeting time includes the robot's own "
        "q -> ctrl map (`hand_ctrl_from_q`, a cached pseudo-inverse product per call). Cost "
        "agreement is ours minus scipy's, relative (negative = ours lower). Target: this "
        "project's goal for the median on a 2-core CPU. The paper's figures are for its whole "
        "wrist and hand stages on laptops/desktops (Table I).",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--out", help="also write the markdown section to this file")
    args = ap.parse_args(argv)
    md = markdown_section(args.frames)
    print(md)
    if args.out:
        with open(args.out, "w") as f:
            f.write(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
