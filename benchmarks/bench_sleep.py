"""MuJoCo's sleeping bodies (`mjENBL_SLEEP`) on and off, for issue 15's env step: step time on
an interleaved replay, and the scripted experts' and the synthetic operator's success, each
pair on the same seeds. Not shipped (benchmarks/README.md, issue 15 round 5).

    uv run python -m benchmarks.bench_sleep timing 6 [TASK ...]   # rounds of the expert's replay
    uv run python -m benchmarks.bench_sleep experts 20 [TASK ...] # seeds per task
    uv run python -m benchmarks.bench_sleep operator 20 stack     # synthetic operator, seeds

Sleeping is switched on at run time in the compiled model (`opt.enableflags`); the replay is
the expert's actions of seed 0 from a sleep-off env, up to the env's time limit, stepped in
both envs from the same reset, rounds alternating the order; CPU time of `step`.
"""

import json
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

from oat_envs.tasks import make_expert

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
ID = {"stack": "Stack-v0", "pick-place": "PickPlace-v0", "take-knife": "TakeKnife-v0"}


def make(task, sleep):
    env = gym.make(f"oat_envs/{ID[task]}", obs_type="state")
    if sleep:
        env.unwrapped.model.opt.enableflags |= SLEEP
    return env


def act(ex, obs):
    return ex.act(obs) if hasattr(ex, "act") else ex(obs)


def expert_run(env, seed):
    obs, _ = env.reset(seed=seed)
    ex = make_expert(env)
    acts = []
    ok = False
    while True:
        a = act(ex, obs)
        acts.append(a)
        obs, r, term, trunc, info = env.step(a)
        ok = ok or bool(info.get("is_success"))
        if term or trunc:
            return ok, acts


def timing(task, rounds):
    envs = {s: make(task, s).unwrapped for s in (False, True)}
    _, acts = expert_run(make(task, False), 0)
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
            env.unwrapped.model.opt.enableflags |= SLEEP
        res["sleep" if s else "base"] = [
            bool(run_trial(env, iface, seed=k)[0]) for k in range(seeds)
        ]
        env.close()
    return res


if __name__ == "__main__":
    what, n = sys.argv[1], int(sys.argv[2])
    tasks = sys.argv[3:] or list(ID)
    for t in tasks:
        t0 = time.time()
        r = {"timing": timing, "experts": experts, "operator": operator}[what](t, n)
        print(
            json.dumps(
                {
                    "what": what,
                    "task": t,
                    "n": n,
                    "wall_s": round(time.time() - t0),
                    **(r if isinstance(r, dict) else {}),
                }
            ),
            flush=True,
        )
