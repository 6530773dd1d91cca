"""The synthetic operator per seed, from the robot's shipped home and from the UR5e home (issue 12).

Each trial is `bench_operator.run_task`'s (`collect.bench.run_trial`, the pipeline's focal guess
300 px, the mild detector model); the "ur5e" env is the same robot with its spec's home replaced
by the UR5e's (as `benchmarks/grasp_home.py` does; the Shadow then without the IK's fingers
above the table, as before its grasp-oriented home), built in the same process and run
interleaved per seed with the shipped one. Prints one line per trial and the totals.

    uv run python -m benchmarks.operator_homes --robot ur5e_shadow --task take-knife \
        --seeds 0-9 --ur5e-seeds 0-4
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from benchmarks.bench_operator import TASKS
from oat_envs.robots import ROBOTS
from oat_envs.robots.ur5e_2f85 import UR5E_HOME


def seed_range(text: str) -> list[int]:
    """ "0-9" or "0,3,5" or "" -> seeds."""
    if not text:
        return []
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def build(robot: str, task: str, home: str):
    from collect.session import make_env, make_oat_interface
    from oat_teleop.sources.synthetic import ErrorModel

    spec = ROBOTS[robot]
    if home == "ur5e":
        fingers = spec.ik_fingers_above_table and robot != "ur5e_shadow"
        ROBOTS._cache[robot] = dataclasses.replace(
            spec, home_arm_q=UR5E_HOME, ik_fingers_above_table=fingers
        )
    try:
        env = make_env(task, robot, ("front",), None, obs_type="state")
    finally:
        ROBOTS._cache[robot] = spec
    iface = make_oat_interface(
        env, "synthetic", intrinsics=None, errors=ErrorModel.mild(), wrist={"refit": False}
    )
    return env, iface


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", required=True, choices=list(ROBOTS))
    p.add_argument("--task", required=True, choices=TASKS)
    p.add_argument("--seeds", default="0-9", help="seeds from the shipped home")
    p.add_argument("--ur5e-seeds", default="", help="seeds from the UR5e home (default none)")
    a = p.parse_args()
    from collect.bench import run_trial

    want = {"shipped": seed_range(a.seeds), "ur5e": seed_range(a.ur5e_seeds)}
    runs = {k: build(a.robot, a.task, k) for k, s in want.items() if s}
    ok: dict[str, list[bool]] = {k: [] for k in runs}
    for seed in sorted(set(want["shipped"]) | set(want["ur5e"])):
        for home, (env, iface) in runs.items():
            if seed not in want[home]:
                continue
            t0 = time.time()
            success, t = run_trial(env, iface, seed=seed)
            ok[home].append(bool(success))
            print(
                f"{a.robot} {a.task} home={home} seed {seed}: {'OK' if success else 'fail'} "
                f"t={t:.1f}s wall {time.time() - t0:.0f}s",
                flush=True,
            )
    for home, v in ok.items():
        print(f"RESULT {a.robot} {a.task} home={home} {sum(v)}/{len(v)}", flush=True)
    for env, _ in runs.values():
        env.close()


if __name__ == "__main__":
    main()
