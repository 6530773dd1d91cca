"""Benchmark the two-arm tasks: scripted-expert success, arm-arm contacts, and the IK cost.

    MUJOCO_GL=egl uv run python -m benchmarks.bench_bimanual [--seeds 20] [--ik-steps 300]
        [--operator-seeds N]

Prints a markdown section (`section()` returns it, for benchmarks/README.md):

- per two-arm task: expert success over seeds 0..N-1, mean time to success, the most
  MuJoCo contacts between an arm0 geom and an arm1 geom in any step (must be 0), and the
  smallest distance between the arms' IK geoms over the episodes;
- the two-handed synthetic operator's success through the OAT pipelines;
- the IK step cost: one `MultiArmIK.solve` of both arms (one QP with the inter-arm
  collision limit) against two single-arm `ArmIK.solve`s (the same 4 iterations each, the
  same targets, no inter-arm limit), interleaved in one run; the ratio is what the shared QP
  and the arm-arm distance pairs cost.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

import oat_envs  # noqa: E402

OPERATOR_SCALE = 2.5  # robot m per hand m of the two-handed operator's clutch mappings


def expert_rows(seeds: int) -> list[str]:
    rows = []
    for name in oat_envs.TASKS.with_arms(2):
        env = oat_envs.make(name)
        u = env.unwrapped
        ok, steps, worst_contacts, clearance = 0, [], 0, np.inf
        for seed in range(seeds):
            obs, _ = env.reset(seed=seed)
            expert = oat_envs.make_expert(env)
            for t in range(env.spec.max_episode_steps):
                obs, _, _, _, info = env.step(expert(obs))
                worst_contacts = max(worst_contacts, u.arm_contacts())
                if t % 10 == 0:
                    clearance = min(clearance, u.ik.arm_distance())
                if info["is_success"]:
                    ok += 1
                    steps.append(t + 1)
                    break
        env.close()
        mean_s = np.mean(steps) / 30 if steps else float("nan")
        rows.append(
            f"| {name} | {ok}/{seeds} | {mean_s:.1f} s | {worst_contacts} | "
            f"{clearance * 1000:.0f} mm |"
        )
    return rows


def operator_episode(task: str, seed: int, scale: float, exact: bool) -> tuple[bool, int, float]:
    """One episode of the two-handed synthetic operator: (success, steps, median wrist error
    [m] of both hands against the operator's true wrists)."""
    from collect.session import VIRTUAL_CAMERA
    from collect.two_hands import SyntheticTwoHands, run_episode

    env = oat_envs.make(task)
    op = SyntheticTwoHands(
        env, VIRTUAL_CAMERA, scale=scale, intrinsics=VIRTUAL_CAMERA if exact else None
    )
    ok, steps = run_episode(op, seed)
    env.close()
    errors = [e for hand in op.wrist_errors for e in hand]
    return ok, steps, float(np.median(errors)) if errors else float("nan")


def operator_rows(
    seeds: int,
    scale: float = OPERATOR_SCALE,
    exact: bool = False,
    workers: int = 1,
    tasks: list[str] | None = None,
) -> list[str]:
    """The two-handed synthetic operator (`collect.two_hands`) through two OAT pipelines:
    per two-arm task (`tasks`, default all), success over seeds 0..N-1 (95 % Wilson
    interval), the mean time to success and the median wrist error; `workers` processes
    share the episodes."""
    from concurrent.futures import ProcessPoolExecutor

    from collect.bench import wilson_ci

    tasks = list(oat_envs.TASKS.with_arms(2)) if tasks is None else tasks
    jobs = [(t, s, scale, exact) for s in range(seeds) for t in tasks]  # both tasks advance
    results = []
    with ProcessPoolExecutor(max(1, workers)) as pool:
        for job, r in zip(jobs, pool.map(operator_episode, *zip(*jobs, strict=True)), strict=True):
            results.append(r)
            print(f"{job[0]} seed {job[1]}: success {r[0]}, {r[1]} steps", file=sys.stderr)
    rows = []
    for name in tasks:
        mine = [r for job, r in zip(jobs, results, strict=True) if job[0] == name]
        steps = [n for ok, n, _ in mine if ok]
        lo, hi = wilson_ci(len(steps), seeds)
        mean_s = np.mean(steps) / 30 if steps else float("nan")
        wrist = np.median([e for _, _, e in mine])
        rows.append(
            f"| {name} | {'exact 500 px' if exact else 'guess 300 px'} | {scale:g} "
            f"| {len(steps)}/{seeds} ({100 * len(steps) / seeds:.0f} % [{100 * lo:.0f}-"
            f"{100 * hi:.0f}]) | {mean_s:.1f} s | {100 * wrist:.1f} cm |"
        )
    return rows


def ik_timing(steps: int) -> tuple[float, float, float]:
    """Median ms per control step, interleaved on the same random target pairs, of (the
    two-arm MultiArmIK step, the same step without the inter-arm limit, two single-arm
    ArmIK steps: the one-arm env's own faster QP with early stopping)."""
    from oat_envs.tasks.expert import topdown_rotation

    two = oat_envs.make("LiftBox").unwrapped
    one = oat_envs.make("Stack").unwrapped
    two.reset(seed=0)
    one.reset(seed=0)
    rng = np.random.default_rng(0)
    arms = two.arms
    with_limit = list(two.ik.limits)
    without = [lim for lim in with_limit if lim is not two.ik.arm_limit]
    times: list[list[float]] = [[], [], []]
    q_one = [one.ik.arm_q, one.ik.arm_q]
    for _ in range(steps):
        targets = []
        for a in arms:
            local = np.array(
                [rng.uniform(0.35, 0.6), rng.uniform(-0.15, 0.15), rng.uniform(0.2, 0.4)]
            )
            targets.append((a.base_to_world(local), topdown_rotation(rng.uniform(-np.pi, 0))))
        q_two = two.ik.arm_qs
        for k, limits in ((0, with_limit), (1, without)):
            two.ik.reset(q_two)  # both variants start from the same configuration
            two.ik.limits = limits
            t0 = time.perf_counter()
            two.ik.solve(targets, two.control_dt)
            times[k].append(time.perf_counter() - t0)
        two.ik.limits = with_limit
        t0 = time.perf_counter()
        for i, (a, (p, r)) in enumerate(zip(arms, targets, strict=True)):
            one.ik.reset(q_one[i])  # each single arm keeps its own state
            one.ik.solve(p - np.asarray(a.base_pos), r, one.control_dt)
            q_one[i] = one.ik.arm_q
        times[2].append(time.perf_counter() - t0)
    a, b, c = (1000 * float(np.median(t)) for t in times)
    return a, b, c


def section(
    seeds: int = 20,
    ik_steps: int = 300,
    operator_seeds: int | None = None,
    operator_intrinsics: str = "guess",
    workers: int = 1,
    tasks: list[str] | None = None,
) -> str:
    """The markdown section; `operator_seeds` (default `seeds`; 0 skips) for the operator,
    whose pipelines get `operator_intrinsics` ("exact": the virtual camera's calibrated focal,
    "guess": the paper's uncalibrated guess)."""
    operator_seeds = seeds if operator_seeds is None else operator_seeds
    lines = [
        f"### Two-arm tasks (bimanual_ur5e_2f85, {seeds} seeds, seeds 0..{seeds - 1})",
        "",
        "| task | expert success | mean time to success | arm0-arm1 contacts (max per step) "
        "| smallest arm-arm IK distance |",
        "| --- | ---: | ---: | ---: | ---: |",
        *(expert_rows(seeds) if seeds > 0 else []),
        "",
    ]
    if operator_seeds > 0:
        lines += [
            f"Two-handed synthetic operator ({operator_seeds} seeds: one simulated person, "
            "`collect.operators`, with two `SyntheticOperator` hands, one camera, "
            "`HandTracker`, one OAT pipeline and clutch per hand; `collect/two_hands.py`):",
            "",
            "| task | pipeline intrinsics | scale | success [95 % CI] | mean time to success "
            "| wrist error median |",
            "| --- | --- | ---: | ---: | ---: | ---: |",
            *operator_rows(
                operator_seeds,
                exact=operator_intrinsics == "exact",
                workers=workers,
                tasks=tasks,
            ),
            "",
        ]
    if ik_steps > 0:
        two, no_limit, one = ik_timing(ik_steps)
        lines += [
            f"IK per control step ({ik_steps} random target pairs, medians, interleaved in one "
            "run):",
            "",
            "| IK step | ms | ratio |",
            "| --- | ---: | ---: |",
            f"| both arms, one QP, with the inter-arm collision limit | {two:.2f} | 1.00 |",
            f"| the same QP without the inter-arm limit (same work otherwise) | {no_limit:.2f} | "
            f"{no_limit / two:.2f} |",
            f"| two single-arm `ArmIK` solves (the one-arm env's own QP, early stop; not the "
            f"same solver) | {one:.2f} | {one / two:.2f} |",
        ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="expert seeds; 0 skips the experts")
    ap.add_argument("--ik-steps", type=int, default=300, help="0 skips the IK timing")
    ap.add_argument("--operator-seeds", type=int, default=None, help="default --seeds; 0 skips")
    ap.add_argument(
        "--operator-intrinsics",
        choices=("exact", "guess"),
        default="guess",
        help="the operator pipelines' intrinsics: the paper's uncalibrated guess (collect's "
        "default without --intrinsics) or the camera's calibrated focal",
    )
    ap.add_argument("--workers", type=int, default=1, help="processes for the operator episodes")
    two_arm = list(oat_envs.TASKS.with_arms(2))
    ap.add_argument(
        "--tasks", nargs="+", choices=two_arm, default=None, help="operator tasks (default all)"
    )
    a = ap.parse_args()
    print(section(a.seeds, a.ik_steps, a.operator_seeds, a.operator_intrinsics, a.workers, a.tasks))


if __name__ == "__main__":
    main()
