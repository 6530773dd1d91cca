"""`collect bench`: task-completion time per task x interface, like the paper's Fig. 10.

Every cell runs N trials (seeds 0..N-1, the same for every interface) with one operator. The
simulated operators are models, documented in `collect.interfaces` and the README: all follow
the same scripted task plan, so differences come from the interface: the keyboard operator
holds one key at a time at robosuite's step sizes, the SpaceMouse operator commands a
saturated 6-D velocity, and the OAT operator is the synthetic human going through the full
OAT pipeline with its detector error model.

Writes one JSON list of rows {task, interface, robot, operator, trials, success_rate,
time_median_s, time_q1_s, time_q3_s} and a PNG bar chart beside it.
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
from collect.loop import StepView, run_episode
from collect.session import make_env

TASKS = tuple(oat_envs.TASKS.slugs)  # command-line names: "pick-place", "take-knife", "stack"

INTERFACES = ("keyboard", "spacemouse", "oat")
ROW_KEYS = (
    "task",
    "interface",
    "robot",
    "operator",
    "trials",
    "success_rate",
    "time_median_s",
    "time_q1_s",
    "time_q3_s",
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="collect bench",
        description="Task-completion-time benchmark across interfaces (the paper's Fig. 10), "
        "with simulated operators (or a person at this machine: --operator human).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--trials", type=int, default=3, help="trials per task x interface")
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
    return p


def make_interface(name: str, operator: str, env: Any, view: Any = None):
    """The interface + operator for one benchmark cell."""
    from collect.interfaces import DeltaController, SimKeyboard, SimSpaceMouse

    layout = env.unwrapped.layout
    if name == "oat":
        from collect.session import make_oat_interface

        return make_oat_interface(env, source="synthetic" if operator == "simulated" else "webcam")
    if operator == "human":
        from collect.devices import KeyboardDevice, SpaceMouseDevice

        device = KeyboardDevice(view) if name == "keyboard" else SpaceMouseDevice()
    else:
        device = SimKeyboard() if name == "keyboard" else SimSpaceMouse()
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
        view.update(
            getattr(src, "last_image", None),
            v.step.frame,
            v.step.wrist,
            getattr(interface, "intrinsics", None),
            env.render() if v.steps % 2 else None,
            status,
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


def open_human_view() -> Any:
    """The live view a person operates through (`--operator human`); a clear error without one."""
    from collect.live_view import LiveView, display_available

    if not display_available():
        raise SystemExit(
            "collect bench --operator human needs a display for the live view (is DISPLAY "
            "set?); without one, run the simulated operators (--operator simulated)"
        )
    return LiveView(title="OAT teleop — collect bench")


def run_bench(args: argparse.Namespace) -> list[dict]:
    from tqdm import tqdm

    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    interfaces = [i.strip() for i in args.interfaces.split(",") if i.strip()]
    for t in tasks:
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
                interface = make_interface(name, args.operator, env, view)
                times, successes = [], []
                for k in range(args.trials):
                    ok, t = run_trial(env, interface, seed=args.seed + k, view=view)
                    successes.append(ok)
                    if ok:
                        times.append(t)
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
                        "time_median_s": float(q[1]),
                        "time_q1_s": float(q[0]),
                        "time_q3_s": float(q[2]),
                        "times_s": [float(x) for x in times],
                    }
                )
        finally:
            env.close()
    bar.close()
    if view is not None:
        view.close()
    return rows


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(r["task"] for r in rows))
    interfaces = list(dict.fromkeys(r["interface"] for r in rows))
    colors = {"keyboard": "#d95f02", "spacemouse": "#7570b3", "oat": "#1b9e77"}
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=120)
    width = 0.8 / max(len(interfaces), 1)
    for j, name in enumerate(interfaces):
        for i, task in enumerate(tasks):
            r = next((r for r in rows if r["task"] == task and r["interface"] == name), None)
            if r is None or not np.isfinite(r["time_median_s"]):
                continue
            x = i + (j - (len(interfaces) - 1) / 2) * width
            err = [[r["time_median_s"] - r["time_q1_s"]], [r["time_q3_s"] - r["time_median_s"]]]
            ax.bar(x, r["time_median_s"], width * 0.9, color=colors.get(name, "gray"),
                   yerr=err, capsize=3, label=name if i == 0 else None)  # fmt: skip
            ax.scatter([x] * len(r["times_s"]), r["times_s"], s=8, color="k", zorder=3)
            ax.text(x, 0.2, f"{100 * r['success_rate']:.0f}%", ha="center", fontsize=7,
                    color="white")  # fmt: skip
    ax.set_xticks(range(len(tasks)), tasks)
    ax.set_ylabel("completion time [s] (median, IQR)")
    robot = rows[0]["robot"] if rows else ""
    ax.set_title(f"Task completion time by interface ({rows[0]['operator']} operators, {robot})")
    ax.legend(frameon=False, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def markdown(rows: list[dict]) -> str:
    lines = [
        "| task | interface | success | median [s] | IQR [s] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {r['interface']} | {100 * r['success_rate']:.0f}% of {r['trials']} "
            f"| {r['time_median_s']:.1f} | {r['time_q1_s']:.1f}–{r['time_q3_s']:.1f} |"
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
