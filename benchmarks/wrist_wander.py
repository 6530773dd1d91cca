"""Wrist-estimate error within an episode of the synthetic operator, Eq. 2 vs the refit (issue 13).

With the clutch mapping only the wrist estimate's motion reaches the robot, so what matters for
teleoperation is how much its error *changes* within an episode, not its mean. Per seed: the
per-frame error (estimate minus the operator's true wrist, camera frame) as its mean and std
over the episode, its frame-to-frame jitter, and the depth error's trend with the hand closure.

    uv run python -m benchmarks.wrist_wander --task stack --seeds 0-5
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.operator_homes import seed_range


def trace(task: str, seeds: list[int], refit: bool, errors: str = "mild") -> list[dict]:
    from benchmarks.bench_operator import operator_env
    from collect.bench import run_trial

    env, iface = operator_env(task, exact=True, error_model=errors, refit=refit)
    loop = iface.closed_loop
    rows: list[np.ndarray] = []
    measure = loop.measure

    def recording(wrist):  # the measurement the loop already makes, kept per frame
        truth = loop.operator.truth
        if wrist is not None and wrist.valid and truth is not None:
            rows.append(np.r_[wrist.position - truth.position, loop.operator.closure])
        return measure(wrist)

    loop.measure = recording
    out = []
    for seed in seeds:
        rows.clear()
        ok, _ = run_trial(env, iface, seed=seed)
        a = np.array(rows)
        err, closure = a[:, :3], a[:, 3]
        slope = np.polyfit(closure, err[:, 2], 1)[0] if np.ptp(closure) > 0 else float("nan")
        jitter = np.abs(np.diff(err, axis=0))
        out.append(
            {
                "seed": seed,
                "success": ok,
                "mean_mm": 1000 * err.mean(0),
                "std_mm": 1000 * err.std(0),
                "jitter_median_mm": 1000 * np.median(jitter, axis=0),
                "jitter_p99_mm": 1000 * np.percentile(jitter, 99, axis=0),
                "depth_per_closure_mm": 1000 * slope,
            }
        )
    env.close()
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="stack")
    p.add_argument("--seeds", default="0-5", help="A-B or a comma list")
    p.add_argument("--errors", choices=("mild", "realistic"), default="mild")
    a = p.parse_args()
    seeds = seed_range(a.seeds)
    print(
        "| wrist | seed | success | depth error mean [mm] | std x / y / z [mm] "
        "| jitter z median / p99 [mm] | depth per full closure [mm] |"
    )
    print("| --- | --- | --- | ---: | --- | --- | ---: |")
    for refit in (False, True):
        for r in trace(a.task, seeds, refit, a.errors):
            sd = " / ".join(f"{v:.1f}" for v in r["std_mm"])
            print(
                f"| {'refit + Eq. 2' if refit else 'Eq. 2'} | {r['seed']} | {r['success']} "
                f"| {r['mean_mm'][2]:.1f} | {sd} | {r['jitter_median_mm'][2]:.1f} / "
                f"{r['jitter_p99_mm'][2]:.1f} | {r['depth_per_closure_mm']:.1f} |"
            )


if __name__ == "__main__":
    main()
