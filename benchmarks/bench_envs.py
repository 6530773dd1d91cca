"""Benchmark the OAT envs: env-step cost and its split, steps/s with and without rendering,
camera-size sweep, expert success.

    MUJOCO_GL=egl uv run python benchmarks/bench_envs.py [--steps 150] [--expert-seeds 20]
    MUJOCO_GL=egl uv run python benchmarks/bench_envs.py --step-only   # the env-step table
    benchmarks/compare/setup.sh && MUJOCO_GL=egl uv run python benchmarks/bench_envs.py --compare

Prints markdown sections; `step_markdown()`, `speed_markdown()` and `expert_markdown()` return
them as strings (for benchmarks/README.md). Rendering is software (llvmpipe) on CPU-only
machines: it dominates the loop. Timings depend on the machine's load; the step table
therefore interleaves ours and the reference in one run and reports their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import oat_envs  # noqa: E402
from oat_envs.env import DEFAULT_CAMERA_HEIGHT, DEFAULT_CAMERA_WIDTH  # noqa: E402
from oat_envs.ik import IKConfig  # noqa: E402


def _rate(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Control steps per second [Hz] while the scripted expert acts (reset excluded)."""
    obs, _ = env.reset(seed=seed)
    expert = oat_envs.make_expert(env)
    for _ in range(5):  # warm-up (renderer creation, caches)
        obs, *_ = env.step(expert(obs))
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(expert(obs))
    return steps / (time.perf_counter() - t0)


def _expert_actions(robot: str, task: str, steps: int, seed: int) -> list[np.ndarray]:
    """The scripted expert's actions over one episode (`steps` long at most)."""
    env = gym.make(oat_envs.ENV_IDS[task], robot=robot)
    obs, _ = env.reset(seed=seed)
    expert = oat_envs.make_expert(env)
    actions = []
    for _ in range(steps):
        actions.append(expert(obs))
        obs, *_ = env.step(actions[-1])
    env.close()
    return actions


class _Timed:
    """Wraps a callable and adds its CPU time [s] to `self.cpu`."""

    def __init__(self, fn: Callable) -> None:
        self.fn, self.cpu = fn, 0.0

    def __call__(self, *args, **kwargs):
        t0 = time.process_time()
        out = self.fn(*args, **kwargs)
        self.cpu += time.process_time() - t0
        return out


def _reference_env(robot: str, task: str) -> gym.Env:
    """The previous IK in the same env: mink's generic `solve_ik`, always 4 iterations."""
    env = gym.make(
        oat_envs.ENV_IDS[task], robot=robot, ik_config=IKConfig(converged_tolerance=(0.0, 0.0))
    )
    ik = env.unwrapped.ik
    ik.qp_step = ik.mink_qp_step
    return env


def step_markdown(
    rounds: int = 5, steps: int = 150, task: str = "Stack", robots: tuple[str, ...] | None = None
) -> str:
    """Markdown: state-only env-step cost per robot, ours vs the previous IK, interleaved.

    Both replay the same expert actions (recorded once) from the same reset; only `env.step`
    is timed, in CPU time of this process (robust to other jobs queueing for the cores) and
    wall time. Rounds alternate reference / ours; totals are summed over the rounds.
    """
    load0 = os.getloadavg()[0]
    lines = [
        f"### Env step, state only ({task}, the expert's actions replayed, {rounds} rounds x "
        f"{steps} steps, interleaved; load avg {load0:.1f} at the start)",
        "",
        "`MUJOCO_GL=egl uv run python benchmarks/bench_envs.py --step-only`",
        "",
        "| robot | IK | steps/s (CPU time) | steps/s (wall) | ms/step (CPU) | IK ms"
        " | physics ms | task + obs ms | IK iterations/step | IK error median / max [mm] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    ratios = []
    for robot in robots or tuple(oat_envs.ROBOTS):
        actions = _expert_actions(robot, task, steps, seed=0)
        envs = {"previous (mink solve_ik x 4)": _reference_env(robot, task),
                "ours": gym.make(oat_envs.ENV_IDS[task], robot=robot)}  # fmt: skip
        stats = {k: {"cpu": 0.0, "wall": 0.0, "ik": 0.0, "task": 0.0, "err": [], "it": 0, "n": 0}
                 for k in envs}  # fmt: skip
        for _ in range(rounds):
            for name, env in envs.items():
                u = env.unwrapped
                env.reset(seed=0)
                ik, ev, ob = _Timed(u.ik.solve), _Timed(u.task.evaluate), _Timed(u._get_obs)
                u.ik.solve, u.task.evaluate, u._get_obs = ik, ev, ob
                it0 = u.ik.iterations_run
                st = stats[name]
                w0, c0 = time.perf_counter(), time.process_time()
                for a in actions:
                    _, _, _, _, info = u.step(a)
                    st["err"].append(info["ik_position_error"])
                st["cpu"] += time.process_time() - c0
                st["wall"] += time.perf_counter() - w0
                st["ik"] += ik.cpu
                st["task"] += ev.cpu + ob.cpu
                st["it"] += u.ik.iterations_run - it0
                st["n"] += len(actions)
                del u.ik.solve, u.task.evaluate, u._get_obs  # back to the class methods
        for name, st in stats.items():
            n = st["n"]
            ms = 1e3 / n
            mj = st["cpu"] - st["ik"] - st["task"]  # the rest: n mj_step + clipping/unpack
            err = 1e3 * np.asarray(st["err"])
            lines.append(
                f"| {robot} | {name} | {n / st['cpu']:.0f} | {n / st['wall']:.0f} | "
                f"{st['cpu'] * ms:.3f} | {st['ik'] * ms:.3f} | {mj * ms:.3f} | "
                f"{st['task'] * ms:.3f} | {st['it'] / n:.2f} | "
                f"{np.median(err):.2f} / {err.max():.2f} |"
            )
        ref, ours = stats.values()
        ratios.append(f"{robot} {ref['cpu'] / ours['cpu']:.2f}x")
        for env in envs.values():
            env.close()
    lines += [
        "",
        f"Speed-up, ours over previous (CPU time, same run): {', '.join(ratios)}. "
        "\"physics\" is the step's remainder (the robot's `n_substeps` mj_step plus action "
        "clipping and unpacking); \"IK error\" is `info['ik_position_error']` (the commanded "
        "pose's distance from the target) along the expert's trajectory. Load avg at the end "
        f"{os.getloadavg()[0]:.1f}.",
    ]
    return "\n".join(lines) + "\n"


def render_markdown(
    steps: int = 150,
    size: tuple[int, int] = (224, 224),
    task: str = "Stack",
    robots: tuple[str, ...] | None = None,
) -> str:
    """Markdown: env steps/s with two cameras at `size` per robot (expert actions replayed)."""
    h, w = size
    lines = [
        f"### Env step + two {h}x{w} cameras ({task}, the expert's actions replayed, "
        f"{steps} steps; load avg {os.getloadavg()[0]:.1f})",
        "",
        f"`MUJOCO_GL=egl uv run python benchmarks/bench_envs.py --render --steps {steps}`",
        "",
        "| robot | steps/s, step + 2 cameras (CPU time) | steps/s (wall) |",
        "| --- | ---: | ---: |",
    ]
    for robot in robots or tuple(oat_envs.ROBOTS):
        actions = _expert_actions(robot, task, steps, seed=0)
        env = gym.make(oat_envs.ENV_IDS[task], robot=robot, obs_type="pixels_agent_pos",
                       camera_height=h, camera_width=w)  # fmt: skip
        env.reset(seed=0)
        env.unwrapped.step(actions[0])  # warm-up: the renderer's creation
        w0, c0 = time.perf_counter(), time.process_time()
        for a in actions[1:]:
            env.unwrapped.step(a)
        n = len(actions) - 1
        cpu, wall = n / (time.process_time() - c0), n / (time.perf_counter() - w0)
        lines.append(f"| {robot} | {cpu:.0f} | {wall:.0f} |")
        env.close()
    lines += ["", "CPU time of this process, the software renderer's (llvmpipe) threads included."]
    return "\n".join(lines) + "\n"


COMPARE_PYTHON = Path(__file__).resolve().parent / "compare" / ".venv" / "bin" / "python"


def _ours_random(robot: str, cams: bool, size: int, steps: int, task: str = "Stack") -> dict:
    """Our env under uniform random actions in its action space (as the references run)."""
    kw = {"obs_type": "pixels_agent_pos", "camera_height": size, "camera_width": size}
    env = gym.make(oat_envs.ENV_IDS[task], robot=robot, **(kw if cams else {}))
    u = env.unwrapped
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(5):
        u.step(env.action_space.sample())
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        u.step(env.action_space.sample())
    row = {
        "env": f"ours {task} ({robot}, mink IK)",
        "config": f"2 cameras {size}x{size}" if cams else "state only",
        "steps_per_s": steps / (time.perf_counter() - w0),
        "cpu_steps_per_s": steps / (time.process_time() - c0),
        "control_hz": 30,
        "substeps": u.n_substeps,
    }
    env.close()
    return row


def compare_markdown(rounds: int = 2, steps: int = 200, size: int = 224) -> str:
    """Markdown: ours vs robosuite 1.5.2 and gym_hil, alternating runs, random actions.

    The references run in their own venv (`benchmarks/compare/setup.sh`); without it the
    section says so instead of a table.
    """
    cmd = (
        "benchmarks/compare/setup.sh && "
        "MUJOCO_GL=egl uv run python benchmarks/bench_envs.py --compare"
    )
    if not COMPARE_PYTHON.is_file():
        return (
            "### Ours vs robosuite and gym_hil\n\nNot run: the reference venv is missing; "
            f"`{cmd}` builds it (~1 min) and runs the comparison.\n"
        )
    script = str(COMPARE_PYTHON.parent.parent.parent / "reference_envs.py")
    runs: dict[tuple[str, str], list[dict]] = {}
    for _ in range(rounds):
        out = subprocess.run(
            [str(COMPARE_PYTHON), script, "--steps", str(steps), "--size", str(size)],
            capture_output=True, text=True, check=True, env={**os.environ, "MUJOCO_GL": "egl"},
        )  # fmt: skip
        rows = [json.loads(x) for x in out.stdout.splitlines() if x.startswith("{")]
        rows += [_ours_random("ur5e_2f85", cams, size, steps) for cams in (False, True)]
        for r in rows:
            runs.setdefault((r["env"], r["config"]), []).append(r)
    lines = [
        f"### Ours vs robosuite and gym_hil ({rounds} alternating rounds x {steps} random "
        f"actions each; load avg {os.getloadavg()[0]:.1f} at the end)",
        "",
        f"`{cmd}`",
        "",
        "| env | config | control Hz (substeps) | steps/s (CPU time) | steps/s (wall) "
        "| simulated s per CPU s |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for (env, config), rs in runs.items():
        cpu = float(np.median([r["cpu_steps_per_s"] for r in rs]))
        wall = float(np.median([r["steps_per_s"] for r in rs]))
        hz = rs[0]["control_hz"]
        lines.append(
            f"| {env} | {config} | {hz} ({rs[0]['substeps']}) | {cpu:.0f} | {wall:.0f} "
            f"| {cpu / hz:.1f} |"
        )
    lines += [
        "",
        "Medians over the rounds. Every env gets uniform random actions in its own action "
        "space (ours: wrist targets anywhere in the workspace box, so the IK runs its full 4 "
        "iterations, slower than on an expert's trajectory). robosuite runs at 30 Hz here to "
        "match ours (its default is 20 Hz); gym_hil at its own 10 Hz. CPU time of each "
        "process (the machine is shared; wall time includes waiting for a core).",
    ]
    return "\n".join(lines) + "\n"


def speed_markdown(steps: int = 150, task: str = "Stack") -> str:
    """Markdown: per robot, steps/s for obs_type state and pixels (front + wrist, default size)."""
    h, w = DEFAULT_CAMERA_HEIGHT, DEFAULT_CAMERA_WIDTH
    cpu = platform.processor() or platform.machine()
    lines = [
        f"### Env speed ({task}, {os.cpu_count()} CPUs, {cpu}, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}, load avg {os.getloadavg()[0]:.1f})",
        "",
        f"| robot | steps/s, state | steps/s, step + 2 cameras {h}x{w} | realtime factor (30 Hz) |",
        "| --- | ---: | ---: | ---: |",
    ]
    for robot in oat_envs.ROBOTS:
        env = gym.make(oat_envs.ENV_IDS[task], robot=robot)
        s = _rate(env, steps)
        env.close()
        env = gym.make(oat_envs.ENV_IDS[task], robot=robot, obs_type="pixels_agent_pos")
        p = _rate(env, steps)
        env.close()
        lines.append(f"| {robot} | {s:.0f} | {p:.0f} | {p / 30:.1f}x |")
    lines += [
        "",
        "| robot | camera size (HxW) | steps/s, step + 2 cameras |",
        "| --- | --- | ---: |",
    ]
    for size in ((96, 128), (128, 128), (240, 320), (480, 640)):
        env = gym.make(
            oat_envs.ENV_IDS[task],
            robot="ur5e_2f85",
            obs_type="pixels_agent_pos",
            camera_height=size[0],
            camera_width=size[1],
        )
        r = _rate(env, max(30, steps // 3))
        env.close()
        lines.append(f"| ur5e_2f85 | {size[0]}x{size[1]} | {r:.0f} |")
    return "\n".join(lines) + "\n"


def expert_markdown(
    seeds: int = 20, robots: tuple[str, ...] | None = None, tasks: tuple[str, ...] | None = None
) -> str:
    """Markdown: scripted-expert success rate per task x robot over `seeds` seeds (no render),
    for `robots` (default: all of oat_envs.ROBOTS)."""
    robots = tuple(oat_envs.ROBOTS) if robots is None else robots
    lines = [
        f"### Scripted expert success ({seeds} seeds, seeds 0..{seeds - 1})",
        "",
        "| task | " + " | ".join(robots) + " |",
        "| --- |" + " ---: |" * len(robots),
    ]
    for task, env_id in oat_envs.ENV_IDS.items():
        if oat_envs.TASKS[task].n_arms != 1:  # two arms: bench_bimanual.py
            continue
        if tasks is not None and task not in tasks:
            continue
        row = []
        for robot in robots:
            env = gym.make(env_id, robot=robot)
            ok, steps = 0, []
            for seed in range(seeds):
                obs, _ = env.reset(seed=seed)
                expert = oat_envs.make_expert(env)
                for t in range(env.spec.max_episode_steps):
                    obs, _, _, _, info = env.step(expert(obs))
                    if info["is_success"]:
                        ok += 1
                        steps.append(t + 1)
                        break
            env.close()
            mean_s = np.mean(steps) / 30 if steps else float("nan")
            row.append(f"{ok}/{seeds} ({mean_s:.1f} s)")
        lines.append(f"| {task} | " + " | ".join(row) + " |")
    lines.append("")
    lines.append("(time to success in brackets, mean over the successful episodes)")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=150, help="timed control steps per config")
    ap.add_argument("--expert-seeds", type=int, default=20, help="0 skips the success table")
    ap.add_argument("--no-speed", action="store_true", help="skip the speed tables")
    ap.add_argument("--step-only", action="store_true", help="only the env-step table")
    ap.add_argument("--compare", action="store_true", help="only the robosuite/gym_hil table")
    ap.add_argument("--render", action="store_true", help="only the two-224x224-camera table")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds of the step table")
    ap.add_argument("--robots", nargs="+", choices=list(oat_envs.ROBOTS), help="default: all")
    ap.add_argument("--tasks", nargs="+", choices=list(oat_envs.ENV_IDS), help="default: all")
    args = ap.parse_args()
    robots = None if args.robots is None else tuple(args.robots)
    if args.step_only:
        print(step_markdown(args.rounds, args.steps, robots=robots))
        return
    if args.compare:
        print(compare_markdown())
        return
    if args.render:
        print(render_markdown(args.steps, robots=robots))
        return
    if not args.no_speed:
        print(step_markdown(args.rounds, args.steps))
        print(render_markdown(args.steps))
        print(compare_markdown())
        print(speed_markdown(args.steps))
    if args.expert_seeds > 0:
        tasks = None if args.tasks is None else tuple(args.tasks)
        print(expert_markdown(args.expert_seeds, robots, tasks))


if __name__ == "__main__":
    main()
