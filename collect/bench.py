"""`collect bench`: task-completion time per task x interface, like the paper's Fig. 10.

Every cell runs N trials (seeds 0..N-1, the same for every interface) with one operator. The
simulated operators are one model of a person (`collect.operators.OperatorModel`: delayed,
noisy perception of the live view, reaction time, closed-loop correction), the same for every
interface; only the hands differ: keys at robosuite's steps, a SpaceMouse deflection at the
device's full-scale speeds, or a human hand through the real OAT pipeline.

Writes one JSON list of rows {task, interface, robot, operator, trials, success_rate,
success_ci95, time_median_s, time_median_ci95_s, time_q1_s, time_q3_s, times_s,
operator_model, source, trial_results} and a PNG chart beside it; `trial_results` has one entry
per trial {seed, success, time_s, objects}, `objects` the final pose of each of the task's
objects, {name: [x, y, z, qw, qx, qy, qz]} (m, world frame), read from MuJoCo when the trial
ended (so a success can be checked against the physics). Intervals: Wilson for the success rate, a
percentile bootstrap (2000 resamples) for the median time of the successful trials.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import oat_envs
from collect.help_format import HelpFormatter
from collect.loop import StepView, run_episode
from collect.session import make_env

WRIST_INSET = (120, 160)  # (H, W) [px] of the wrist camera drawn in the live view
# command-line names of the one-arm tasks: "pick-place", "take-knife", "stack"
TASKS = tuple(e.slug for e in oat_envs.TASKS.with_arms(1).values())

INTERFACES = ("keyboard", "spacemouse", "oat")
ROW_KEYS = (
    "task",
    "interface",
    "robot",
    "operator",
    "trials",
    "success_rate",
    "success_ci95",
    "time_median_s",
    "time_median_ci95_s",
    "time_q1_s",
    "time_q3_s",
    "times_s",
    "operator_model",
    "source",
    "trial_results",
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="collect bench",
        description="Task-completion-time benchmark across interfaces (the paper's Fig. 10), "
        "with simulated operators (or a person at this machine: --operator human).",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--trials", type=int, default=10, help="trials per task x interface")
    p.add_argument("--out", type=Path, default=Path("benchmarks/results/completion_time.json"))
    p.add_argument("--tasks", default=",".join(TASKS), help="comma-separated tasks")
    p.add_argument("--interfaces", default=",".join(INTERFACES), help="comma-separated")
    p.add_argument("--robot", default="ur5e_2f85")
    p.add_argument(
        "--operator",
        choices=("simulated", "human"),
        default="simulated",
        help="simulated operator models, or you at this machine (needs a display and device)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the first trial")
    p.add_argument(
        "--source",
        default="webcam:0",
        help="--operator human, OAT: the hand source the person is seen through (webcam[:N]); "
        "a video:PATH or replay:PATH stands in for the camera in tests (the clutch stays the "
        "person's: `space`)",
    )
    return p


def make_interface(
    name: str,
    operator: str,
    env: Any,
    view: Any = None,
    model: Any = None,
    source: str = "webcam:0",
):
    """The interface + operator for one benchmark cell; simulated operators all follow `model`
    (`collect.operators.OperatorModel`). A person's OAT interface reads `source` and leaves
    the clutch to them (`space` in the live view), whatever the source."""
    from collect.interfaces import DeltaController
    from collect.operators import SimKeyboard, SimSpaceMouse

    layout = env.unwrapped.layout
    if name == "oat":
        from collect.session import make_oat_interface

        if operator == "simulated":
            # the pipeline gets the paper's uncalibrated guess, not the virtual camera's focal
            return make_oat_interface(env, "synthetic", operator_model=model)
        return make_oat_interface(env, source=source, operated_by_person=True)
    if operator == "human":
        from collect.devices import KeyboardDevice, SpaceMouseDevice

        device = KeyboardDevice(view) if name == "keyboard" else SpaceMouseDevice()
    else:
        device = SimKeyboard(model) if name == "keyboard" else SimSpaceMouse(model)
    return DeltaController(name, device, layout)


def run_trial(
    env: Any, interface: Any, seed: int, hold_steps: int = 10, view: Any = None
) -> tuple[bool, float]:
    """One trial (the collect episode loop, nothing recorded); returns (success, completion
    time [s] of simulated time: to the step where the held success began).

    With a live view (a person operating: `--operator human`) the loop runs in real time,
    shows the view, and reads the person's keys: `space` engages/disengages the OAT clutch
    (the keyboard interface reads its own `space` for the gripper), `q`/`esc` stop the bench.
    """
    dt = env.unwrapped.control_dt
    clutch = ("space",) if hasattr(interface, "toggle_clutch") else ()

    def show(v: StepView) -> None:
        keys = view.take_key_presses(("q", "escape", *clutch))
        if view.quit_requested or "q" in keys or "escape" in keys:
            raise KeyboardInterrupt("quit from the live view")
        if keys.count("space") % 2:
            interface.toggle_clutch()
        src = getattr(interface, "source", None)
        engaged = "ENGAGED" if v.step.engaged else "clutch open (space)"
        status = f"trial seed {seed}  t={v.steps * dt:4.1f}s  success={v.success}  {engaged}"
        draw = bool(v.steps % 2)  # the scene every other step: rendering is the loop's cost
        view.update(
            getattr(src, "last_image", None),
            v.step.frame,
            v.step.wrist,
            getattr(interface, "intrinsics", None),
            env.render() if draw else None,
            status,
            insets=[("wrist", env.unwrapped.render_camera("wrist", *WRIST_INSET))] if draw else (),
        )

    out = run_episode(
        env,
        interface,
        seed,
        hold_steps=hold_steps,
        on_step=None if view is None else show,
        fps=None if view is None else 1.0 / dt,
    )
    if out.success_step is not None:
        return True, out.success_step * dt
    return False, out.steps * dt


def final_objects(env: Any) -> dict[str, list[float]]:
    """The task's objects as the trial left them: {name: [x, y, z, qw, qx, qy, qz]}."""
    u = env.unwrapped
    out = {}
    for name in u.task.object_names:
        pos, quat = u.object_pose(name)
        out[name] = [float(v) for v in (*pos, *quat)]
    return out


def open_human_view() -> Any:
    """The live view a person operates through (`--operator human`); a clear error without one."""
    from collect.live_view import LiveView, display_available

    if not display_available():
        raise SystemExit(
            "collect bench --operator human needs a display for the live view (is DISPLAY "
            "set?); without one, run the simulated operators (--operator simulated)"
        )
    return LiveView(title="OAT teleop — collect bench")


def wilson_ci(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (float(max(0.0, centre - half)), float(min(1.0, centre + half)))


def median_ci(times: list[float], resamples: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the median (nan for fewer than 2 values)."""
    if len(times) < 2:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    a = np.asarray(times, float)
    meds = np.median(a[rng.integers(0, a.size, (resamples, a.size))], axis=1)
    lo, hi = np.percentile(meds, [2.5, 97.5])
    return (float(lo), float(hi))


def run_bench(args: argparse.Namespace) -> list[dict]:
    from tqdm import tqdm

    from collect.operators import OperatorModel

    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    interfaces = [i.strip() for i in args.interfaces.split(",") if i.strip()]
    two_arm = {e.slug for e in oat_envs.TASKS.with_arms(2).values()}
    for t in tasks:
        if t in two_arm:
            raise SystemExit(
                f"collect bench: {t} has two arms and bench runs one-arm tasks only "
                f"({', '.join(sorted(TASKS))}); benchmark the two-handed operator with "
                "`python -m benchmarks.bench_bimanual`"
            )
        if t not in TASKS:
            raise SystemExit(f"unknown task {t!r}; valid: {sorted(TASKS)}")
    for i in interfaces:
        if i not in INTERFACES:
            raise SystemExit(f"unknown interface {i!r}; valid: {list(INTERFACES)}")
    rows = []
    view = open_human_view() if args.operator == "human" else None
    bar = tqdm(total=len(tasks) * len(interfaces) * args.trials, desc="bench", unit="trial")
    for task in tasks:
        env = make_env(task, args.robot, ("front",), None, obs_type="state")
        try:
            for name in interfaces:
                model = OperatorModel()
                interface = make_interface(
                    name, args.operator, env, view, model=model, source=args.source
                )
                times, successes, trial_results = [], [], []
                for k in range(args.trials):
                    ok, t = run_trial(env, interface, seed=args.seed + k, view=view)
                    successes.append(ok)
                    if ok:
                        times.append(t)
                    trial_results.append(
                        {"seed": args.seed + k, "success": ok, "time_s": float(t),
                         "objects": final_objects(env)}
                    )  # fmt: skip
                    bar.update(1)
                    bar.set_postfix_str(f"{task}/{name}: {'ok' if ok else 'fail'} {t:.1f}s")
                if hasattr(interface, "close"):
                    interface.close()  # a webcam, a SpaceMouse: released before the next cell
                q = np.percentile(times, [25, 50, 75]) if times else [np.nan] * 3
                rows.append(
                    {
                        "task": task,
                        "interface": name,
                        "robot": args.robot,
                        "operator": args.operator,
                        "trials": args.trials,
                        "success_rate": float(np.mean(successes)),
                        "success_ci95": wilson_ci(sum(successes), len(successes)),
                        "time_median_s": float(q[1]),
                        "time_median_ci95_s": median_ci(times),
                        "time_q1_s": float(q[0]),
                        "time_q3_s": float(q[2]),
                        "times_s": [float(x) for x in times],
                        "operator_model": model.to_dict() if args.operator == "simulated" else None,
                        "source": _source_label(name, args),
                        "trial_results": trial_results,
                    }
                )
        finally:
            env.close()
    bar.close()
    if view is not None:
        view.close()
    return rows


def _source_label(interface: str, args: argparse.Namespace) -> str | None:
    """What the OAT interface read: the synthetic operator, or the person's source."""
    if interface != "oat":
        return None
    return "synthetic" if args.operator == "simulated" else args.source


def plot(rows: list[dict], path: Path) -> None:
    """Median completion time with its 95 % interval per cell, every successful trial as a
    dot, and the success rate (with its interval) under each bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(r["task"] for r in rows))
    interfaces = list(dict.fromkeys(r["interface"] for r in rows))
    colors = {"keyboard": "#d95f02", "spacemouse": "#7570b3", "oat": "#1b9e77"}
    fig, ax = plt.subplots(figsize=(8, 4.4), dpi=120)
    width = 0.8 / max(len(interfaces), 1)
    top = max([max(r["times_s"], default=0.0) for r in rows] + [1.0])
    for j, name in enumerate(interfaces):
        for i, task in enumerate(tasks):
            r = next((r for r in rows if r["task"] == task and r["interface"] == name), None)
            if r is None:
                continue
            x = i + (j - (len(interfaces) - 1) / 2) * width
            med = r["time_median_s"]
            if np.isfinite(med):
                lo, hi = r.get("time_median_ci95_s", (np.nan, np.nan))
                err = [[med - lo], [hi - med]] if np.isfinite(lo) else None
                ax.bar(x, med, width * 0.9, color=colors.get(name, "gray"), alpha=0.85,
                       yerr=err, capsize=3, label=name if i == 0 else None)  # fmt: skip
                jitter = np.linspace(-0.25, 0.25, len(r["times_s"])) * width
                ax.scatter(x + jitter, r["times_s"], s=7, color="k", zorder=3)
            s_lo, s_hi = r.get("success_ci95", (np.nan, np.nan))
            ax.text(x, -0.06 * top, f"{100 * r['success_rate']:.0f}%", ha="center", va="top",
                    fontsize=7)  # fmt: skip
            ax.text(x, -0.11 * top, f"[{100 * s_lo:.0f}-{100 * s_hi:.0f}]", ha="center",
                    va="top", fontsize=5.5, color="0.35")  # fmt: skip
    ax.set_xticks(range(len(tasks)), tasks)
    ax.tick_params(axis="x", pad=26)
    ax.set_ylim(0, top * 1.08)
    ax.set_ylabel("completion time [s]\n(median, 95 % CI; dots: trials)")
    robot = rows[0]["robot"] if rows else ""
    n = rows[0]["trials"] if rows else 0
    who = "simulated operator model" if rows and rows[0]["operator"] == "simulated" else "person"
    ax.set_title(f"Task completion time by interface ({who}, {robot}, {n} trials per cell)",
                 fontsize=10)  # fmt: skip
    ax.legend(frameon=False, fontsize=8, ncol=len(interfaces), loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    fig.text(0.01, 0.01, "under each bar: success rate [95 % Wilson CI]", fontsize=6.5,
             color="0.35")  # fmt: skip
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def markdown(rows: list[dict]) -> str:
    lines = [
        "| task | interface | success [95 % CI] | median [s] [95 % CI] | IQR [s] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        s_lo, s_hi = r["success_ci95"]
        t_lo, t_hi = r["time_median_ci95_s"]
        lines.append(
            f"| {r['task']} | {r['interface']} | {100 * r['success_rate']:.0f}% of {r['trials']} "
            f"[{100 * s_lo:.0f}-{100 * s_hi:.0f}] | {r['time_median_s']:.1f} "
            f"[{t_lo:.1f}-{t_hi:.1f}] | {r['time_q1_s']:.1f}–{r['time_q3_s']:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.trials < 1:
        raise SystemExit("--trials must be at least 1")
    t0 = time.perf_counter()
    try:
        rows = run_bench(args)
    except KeyboardInterrupt as e:
        raise SystemExit(f"collect bench: stopped ({e or 'Ctrl-C'}); no results written") from e
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=2))
    png = args.out.with_suffix(".png")
    plot(rows, png)
    print(markdown(rows))
    print(f"wrote {args.out} and {png} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0
