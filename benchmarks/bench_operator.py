"""The synthetic operator through the full OAT pipeline into each task (issue 4).

For every task, N seeds: the simulated operator (`collect.operators.OperatorModel`: delayed,
noisy view of the scene, reaction time, closed-loop correction) moves the synthetic human hand
(default detector error model); its HandFrames go through wrist estimation, retargeting,
stabilisation and the clutch mapping into the env. Two pipeline intrinsics: the paper's
uncalibrated guess (300 px, the default, what a user without `--intrinsics` has) and the
virtual camera's exact 500 px (only there is the wrist error against the operator's true wrist
a measure of the estimator; with the guess it is dominated by the 40 % focal error).

    uv run python -m benchmarks.bench_operator --seeds 20
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

import numpy as np

import oat_envs

# command-line names, "pick-place", ...; the two-arm tasks need a two-handed operator
TASKS = tuple(e.slug for e in oat_envs.TASKS.with_arms(1).values())


def operator_env(
    task: str,
    robot: str = "ur5e_2f85",
    exact: bool = False,
    error_model: str = "mild",
    refit: bool = False,
    error_overrides: dict[str, float] | None = None,
    refit_rotation: bool = False,
    operator: dict[str, float] | None = None,
):
    """(state-only env, synthetic-operator OAT interface) for one benchmark setting.

    error_model: "mild" (`ErrorModel.mild()`, what collect's operator uses) or "realistic"
    (`ErrorModel()`, MediaPipe's measured errors, issue 13), with `error_overrides` (field ->
    value) replaced in it; exact: the virtual camera's 500 px focal instead of the guess; refit:
    `WristEstimator(refit=True)`, refit_rotation: the wrist rotation from the refit too
    (`WristEstimator(refit_rotation=True)`); operator: `OperatorModel` fields replaced (the
    simulated person, e.g. alignment_range_m=0 for one who judges objects on the front view
    only)."""
    import dataclasses

    from collect.operators import OperatorModel
    from collect.session import VIRTUAL_CAMERA, make_env, make_oat_interface
    from oat_teleop.sources.synthetic import ErrorModel

    env = make_env(task, robot, ("front",), None, obs_type="state")
    model = ErrorModel() if error_model == "realistic" else ErrorModel.mild()
    model = dataclasses.replace(model, **(error_overrides or {}))
    iface = make_oat_interface(
        env,
        "synthetic",
        intrinsics=VIRTUAL_CAMERA if exact else None,
        errors=model,
        wrist={"refit": refit or refit_rotation, "refit_rotation": refit_rotation},
        operator_model=OperatorModel(**(operator or {})),
    )
    return env, iface


def run_task(task: str, seeds: int, **setting: Any) -> dict:
    """`seeds` trials of the synthetic operator in one setting (`operator_env`'s keyword
    arguments: robot, exact, error_model, refit, error_overrides, refit_rotation, operator)."""
    from collect.bench import run_trial, wilson_ci

    exact = bool(setting.get("exact", False))
    env, iface = operator_env(task, **setting)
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
        "intrinsics": "exact 500 px" if exact else "guess 300 px",
        "seeds": seeds,
        "success_rate": len(ok) / seeds,
        "success_ci95": wilson_ci(len(ok), seeds),
        "time_median_s": float(np.median(ok)) if ok else float("nan"),
        "wrist_err_median_m": float(np.median(e)) if e.size else float("nan"),
        "wrist_err_p95_m": float(np.percentile(e, 95)) if e.size else float("nan"),
        "failed_seeds": [k for k, (s, _) in enumerate(results) if not s],
    }


def markdown(rows: list[dict]) -> str:
    lines = [
        "| task | pipeline intrinsics | seeds | success [95 % CI] | median time [s] "
        "| wrist error median [cm] | p95 [cm] |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lo, hi = r["success_ci95"]
        lines.append(
            f"| {r['task']} | {r['intrinsics']} | {r['seeds']} | {100 * r['success_rate']:.0f}% "
            f"[{100 * lo:.0f}-{100 * hi:.0f}] "
            f"| {r['time_median_s']:.1f} | {100 * r['wrist_err_median_m']:.1f} "
            f"| {100 * r['wrist_err_p95_m']:.1f} |"
        )
    return "\n".join(lines)


def section(seeds: int = 20) -> str:
    t0 = time.perf_counter()
    rows = [run_task(t, seeds, exact=x) for t in TASKS for x in (False, True)]
    cmd = f"uv run python -m benchmarks.bench_operator --seeds {seeds}"
    return (
        "### Synthetic operator through the full OAT pipeline (ur5e_2f85)\n\n"
        f"`{cmd}` ({time.perf_counter() - t0:.0f} s); the operator model is the one of the "
        "completion-time table below (its parameters are listed there).\n\n"
        + markdown(rows)
        + "\n\nWith the exact focal the wrist error is the estimator's own (the 5 % "
        "hand-scale error at ~0.65 m dominates); with the guess it includes the 40 % focal "
        "error, which scales depth, so the clutch's relative motion in depth is 0.6x and the "
        "operator's closed loop makes up the rest.\n"
    )


def field_overrides(
    parser: argparse.ArgumentParser, flag: str, items: list[str], cls: type
) -> dict[str, float]:
    """`FIELD=NUMBER` items -> {field: value} for dataclass `cls`; a wrong field or value
    exits through `parser.error` with one line naming the valid fields."""
    names, out = {f.name for f in dataclasses.fields(cls)}, {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            if not sep or key not in names:
                raise ValueError
            out[key] = float(value)
        except ValueError:
            parser.error(f"{flag} {item!r}: want FIELD=NUMBER with FIELD one of {sorted(names)}")
    return out


if __name__ == "__main__":
    from oat_teleop.sources.synthetic import ErrorModel

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--tasks", default=",".join(TASKS))
    p.add_argument("--intrinsics", choices=("both", "guess", "exact"), default="both")
    p.add_argument("--robot", default="ur5e_2f85", help="a robot of oat_envs.ROBOTS")
    p.add_argument("--errors", choices=("mild", "realistic"), default="mild")
    p.add_argument("--refit", action="store_true", help="WristEstimator(refit=True)")
    p.add_argument(
        "--refit-rotation",
        action="store_true",
        help="the wrist rotation from the refit as well (implies --refit)",
    )
    p.add_argument(
        "--error",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one field of the detector error model (repeatable), e.g. "
        "rotation_error_deg=0 to see what one error costs",
    )
    p.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one field of the simulated person's OperatorModel (repeatable), e.g. "
        "alignment_range_m=0 for one who judges objects on the front view only",
    )
    a = p.parse_args()
    from collect.operators import OperatorModel

    overrides = field_overrides(p, "--error", a.error, ErrorModel)
    operator = field_overrides(p, "--model", a.model, OperatorModel)
    print(
        f"robot {a.robot}; detector error model: {a.errors} {overrides or ''}; "
        f"wrist refit: {a.refit or a.refit_rotation}, its rotation: {a.refit_rotation}; "
        f"operator model: {operator or 'default'}"
    )
    rows = [
        run_task(
            t,
            a.seeds,
            robot=a.robot,
            exact=bool(x),
            error_model=a.errors,
            refit=a.refit,
            error_overrides=overrides,
            refit_rotation=a.refit_rotation,
            operator=operator,
        )
        for t in a.tasks.split(",")
        for x in {"both": (0, 1), "guess": (0,), "exact": (1,)}[a.intrinsics]
    ]
    print(markdown(rows))
    for r in rows:  # for paired comparisons of two runs on the same seeds
        print(f"{r['task']} ({r['intrinsics']}): failed seeds {r['failed_seeds']}")
