"""Benchmark the OAT envs: steps/s with and without rendering, camera-size sweep, expert success.

    MUJOCO_GL=egl uv run python benchmarks/bench_envs.py [--steps 150] [--expert-seeds 20]

Prints markdown sections; `speed_markdown()` and `expert_markdown()` return them as strings
(for benchmarks/README.md). Rendering is software (llvmpipe) on CPU-only machines: it
dominates the loop. Timings depend on the machine's load; state it beside the numbers.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import oat_envs  # noqa: E402
from oat_envs.env import DEFAULT_CAMERA_HEIGHT, DEFAULT_CAMERA_WIDTH  # noqa: E402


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


def expert_markdown(seeds: int = 20, robots: tuple[str, ...] | None = None) -> str:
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
    ap.add_argument("--robots", nargs="+", choices=list(oat_envs.ROBOTS), help="default: all")
    args = ap.parse_args()
    if not args.no_speed:
        print(speed_markdown(args.steps))
    if args.expert_seeds > 0:
        robots = None if args.robots is None else tuple(args.robots)
        print(expert_markdown(args.expert_seeds, robots))


if __name__ == "__main__":
    main()
