"""MuJoCo's sleeping bodies (`mjENBL_SLEEP`) on and off, for issue 15's env step: step time on
an interleaved replay, and the scripted experts' and the synthetic operator's success, each
pair on the same seeds. Not shipped (benchmarks/README.md, issue 15 round 5).

    uv run python -m benchmarks.bench_sleep timing 6 [TASK ...]   # rounds of the expert's replay
    uv run python -m benchmarks.bench_sleep experts 20 [TASK ...] # seeds per task
    uv run python -m benchmarks.bench_sleep operator 20 stack     # synthetic operator, seeds

Sleeping is switched on at run time in the compiled model (`opt.enableflags`); the replay is
the expert's actions of seed 0 from a sleep-off env, up to 10 steps after its first success
(the part of an episode `collect` records; round 5 replayed to the time limit), stepped in
both envs from the same reset, rounds alternating the order; CPU time of `step`.
"""

import argparse
import json
import time

import gymnasium as gym
import mujoco
import numpy as np

from oat_envs.tasks import TASKS, make_expert

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
SUCCESS_TAIL = 10  # the replay stops this many steps into success: no resting tail
SINGLE_ARM = [e.slug for e in TASKS.with_arms(1).values()]  # "pick-place", ...


def enable_sleep(env: gym.Env) -> None:
    """Switch sleeping on in the env's compiled model (the only difference between the pair)."""
    env.unwrapped.model.opt.enableflags |= SLEEP


def make(task, sleep):
    env = gym.make(TASKS.resolve(task).env_id, obs_type="state")
    if sleep:
        enable_sleep(env)
    return env


def expert_run(env, seed, tail=None):
    """(success, actions) of the expert's episode; with `tail`, cut `tail` steps after the first
    success (what `collect` records with its default success hold), else to the time limit."""
    obs, _ = env.reset(seed=seed)
    ex = make_expert(env)
    acts = []
    first = None
    while True:
        a = ex(obs)
        acts.append(a)
        obs, r, term, trunc, info = env.step(a)
        if first is None and info.get("is_success"):
            first = len(acts)
        if term or trunc or (tail is not None and first is not None and len(acts) >= first + tail):
            return first is not None, acts


def timing(task, rounds):
    envs = {s: make(task, s).unwrapped for s in (False, True)}
    _, acts = expert_run(make(task, False), 0, tail=SUCCESS_TAIL)
    per = {False: [], True: []}
    for r in range(rounds):
        for s in (False, True) if r % 2 == 0 else (True, False):
            e = envs[s]
            e.reset(seed=0)
            t = 0.0
            for a in acts:
                t0 = time.process_time()
                e.step(a)
                t += time.process_time() - t0
            per[s].append(1000 * t / len(acts))
    ratio = [b / s for b, s in zip(per[False], per[True], strict=True)]
    return {
        "task": task,
        "steps": len(acts),
        "base_ms": float(np.median(per[False])),
        "sleep_ms": float(np.median(per[True])),
        "speedup_median": float(np.median(ratio)),
        "speedup_range": [float(min(ratio)), float(max(ratio))],
    }


def experts(task, seeds):
    out = {}
    for s in (False, True):
        env = make(task, s)
        out["sleep" if s else "base"] = sum(expert_run(env, k)[0] for k in range(seeds))
    return out


def operator(task, seeds):
    from benchmarks.bench_operator import operator_env
    from collect.bench import run_trial

    res = {}
    for s in (False, True):
        env, iface = operator_env(task)
        if s:
            enable_sleep(env)
        res["sleep" if s else "base"] = [
            bool(run_trial(env, iface, seed=k)[0]) for k in range(seeds)
        ]
        env.close()
    return res


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=("timing", "experts", "operator"))
    p.add_argument("n", type=int, help="timing: rounds; experts / operator: seeds per task")
    p.add_argument("tasks", nargs="*", choices=SINGLE_ARM, help="default: all three")
    a = p.parse_args(argv)
    run = {"timing": timing, "experts": experts, "operator": operator}[a.what]
    for t in a.tasks or SINGLE_ARM:
        t0 = time.time()
        r = run(t, a.n)
        row = {"what": a.what, "task": t, "n": a.n, "wall_s": round(time.time() - t0), **r}
        print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
