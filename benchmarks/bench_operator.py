"""The synthetic operator through the full OAT pipeline into each task (issue 4).

For every task, N seeds: the synthetic human (default error model) watches the scripted
expert's plan, its HandFrames go through wrist estimation, retargeting, stabilisation and the
clutch mapping into the env. Reports the success rate and the wrist-position error of the
estimate against the operator's true wrist (camera frame), with the default intrinsics.

    uv run python -m benchmarks.bench_operator --seeds 20
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import oat_envs

TASKS = tuple(oat_envs.TASKS.slugs)  # command-line names, "pick-place", ...


def run_task(task: str, seeds: int, robot: str = "ur5e_2f85") -> dict:
    from collect.bench import run_trial
    from collect.session import make_env, make_oat_interface

    env = make_env(task, robot, ("front",), None, obs_type="state")
    iface = make_oat_interface(env, "synthetic")
    errors: list[float] = []
    results = []
    for s in range(seeds):
        results.append(run_trial(env, iface, seed=s))
        errors.extend(iface.closed_loop.wrist_errors)  # per-frame |estimate - truth| of that trial
    env.close()
    ok = [t for s, t in results if s]
    e = np.asarray(errors)
    return {
        "task": task,
        "seeds": seeds,
        "success_rate": len(ok) / seeds,
        "time_median_s": float(np.median(ok)) if ok else float("nan"),
        "wrist_err_median_m": float(np.median(e)) if e.size else float("nan"),
        "wrist_err_p95_m": float(np.percentile(e, 95)) if e.size else float("nan"),
    }


def markdown(rows: list[dict]) -> str:
    lines = [
        "| task | seeds | success | median time [s] | wrist error median [cm] | p95 [cm] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {r['seeds']} | {100 * r['success_rate']:.0f}% "
            f"| {r['time_median_s']:.1f} | {100 * r['wrist_err_median_m']:.1f} "
            f"| {100 * r['wrist_err_p95_m']:.1f} |"
        )
    return "\n".join(lines)


def section(seeds: int = 20) -> str:
    t0 = time.perf_counter()
    rows = [run_task(t, seeds) for t in TASKS]
    cmd = f"uv run python -m benchmarks.bench_operator --seeds {seeds}"
    return (
        "### Synthetic operator through the full OAT pipeline (ur5e_2f85)\n\n"
        f"`{cmd}` ({time.perf_counter() - t0:.0f} s)\n\n" + markdown(rows) + "\n"
    )


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--tasks", default=",".join(TASKS))
    a = p.parse_args()
    print(markdown([run_task(t, a.seeds) for t in a.tasks.split(",")]))
