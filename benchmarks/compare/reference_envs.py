"""Steps/s of reference simulators, run in their own venv (robosuite 1.5.2 needs mujoco < 3.10).

    benchmarks/compare/setup.sh                    # builds benchmarks/compare/.venv (~1 min)
    benchmarks/compare/.venv/bin/python benchmarks/compare/reference_envs.py --steps 300

Prints one JSON line per configuration: {"env", "config", "steps_per_s", "cpu_steps_per_s",
"control_hz", "substeps"}. robosuite Stack (Panda, its default OSC_POSE controller) and gym_hil
PandaPickCubeBase (LeRobot's HIL env, opspace control); random actions in the action space,
reset excluded. Imports nothing of this project (other venv, other mujoco).
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402


def _time(step, sample, steps: int) -> tuple[float, float]:
    for _ in range(5):  # warm-up (renderer creation)
        step(sample())
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        step(sample())
    return steps / (time.perf_counter() - w0), steps / (time.process_time() - c0)


def robosuite_rows(steps: int, size: int) -> list[dict]:
    import robosuite

    rows = []
    for cams in (False, True):
        env = robosuite.make(
            "Stack",
            robots="Panda",
            has_renderer=False,
            has_offscreen_renderer=cams,
            use_camera_obs=cams,
            camera_names=["frontview", "robot0_eye_in_hand"],
            camera_heights=size,
            camera_widths=size,
            control_freq=30,
            horizon=100000,
        )
        env.reset()
        low, high = env.action_spec
        rng = np.random.default_rng(0)
        wall, cpu = _time(env.step, lambda r=rng, lo=low, hi=high: r.uniform(lo, hi), steps)
        rows.append(
            {
                "env": f"robosuite {robosuite.__version__} Stack (Panda, OSC_POSE)",
                "config": f"2 cameras {size}x{size}" if cams else "state only",
                "steps_per_s": wall,
                "cpu_steps_per_s": cpu,
                "control_hz": 30,
                "substeps": int(round(env.control_timestep / env.model_timestep)),
            }
        )
        env.close()
    return rows


def gym_hil_rows(steps: int) -> list[dict]:
    import gym_hil  # noqa: F401  (registers the ids)
    import gymnasium as gym

    env = gym.make("gym_hil/PandaPickCubeBase-v0")
    env.reset(seed=0)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    space = env.action_space

    def step(a):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    wall, cpu = _time(step, lambda: rng.uniform(space.low, space.high), steps)
    dt = getattr(u, "_control_dt", None) or getattr(u, "control_dt", None)
    sim_dt = u.model.opt.timestep
    return [
        {
            "env": "gym_hil 0.1.14 PandaPickCubeBase (opspace)",
            "config": "state only",
            "steps_per_s": wall,
            "cpu_steps_per_s": cpu,
            "control_hz": round(1.0 / dt) if dt else None,
            "substeps": int(round(dt / sim_dt)) if dt else None,
        }
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--size", type=int, default=224, help="camera height = width [px]")
    a = ap.parse_args()
    for row in robosuite_rows(a.steps, a.size) + gym_hil_rows(a.steps):
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
