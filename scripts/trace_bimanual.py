"""Per-seed failure phases of the two-handed synthetic operator (issue 14).

    MUJOCO_GL=egl uv run python scripts/trace_bimanual.py --task LiftBox --seeds 0-9 [--workers 2]
        [--log-every 15] [--intrinsics exact] [--model FIELD=VALUE ...]

For each seed: success, the plan phase the operator was in when the episode ended (its
horizon), the phases where a retry started, and per arm the true grasp centre's distance to
its grasp point when the hand began to close (lateral across the closing line and vertical).
Prints a markdown table and the phase counts; with `--log-every N`, also every N steps and at
each phase change (to stderr, as the episode runs): time, phase, retries, the object's height
and tilt [deg], and per arm its true grasp centre − grasp point in the gripper frame (along,
across the closing line, down) [cm], that across offset as the operator sees it (late,
biased), whether its hand touches the object and its commanded hand ctrl. With `--expert`, the
scripted expert on the env's exact state runs the same seeds instead (no operator). Last, the
median time spent in each plan phase (all its visits in an episode summed), over the seeds
that succeeded: where an operator's episode is slower than the expert's.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from benchmarks.bench_operator import field_overrides  # noqa: E402
from benchmarks.operator_homes import seed_range  # noqa: E402
from collect.operators import OperatorModel  # noqa: E402

#: which step of the task each plan phase belongs to (the brief's failure phases)
STAGE = {
    "above": "approach", "align": "approach", "descend": "approach", "close": "grasp close",
    "lift": "lift", "let_go": "retry", "hop": "approach",
    "arm0_above": "approach", "arm0_align": "approach", "arm0_descend": "approach",
    "arm0_close": "grasp close", "arm0_lift": "lift", "arm0_carry": "lift",
    "arm1_above": "transfer", "arm1_align": "transfer", "arm1_hop": "transfer",
    "arm1_descend": "transfer",
    "arm1_close": "transfer", "arm0_release": "transfer", "arm0_up": "transfer",
    "arm1_carry": "place", "arm1_lower": "place", "arm1_release": "place",
    "arm1_retreat": "place", "done": "done",
}  # fmt: skip


def grasp_points(u, task: str) -> list[np.ndarray]:
    from oat_envs.tasks.handover import GRASP_ALONG as HG
    from oat_envs.tasks.handover import bar_point
    from oat_envs.tasks.lift_box import GRASP_ALONG as LG

    if task == "LiftBox":
        p, q = u.object_pose("box")
        return [bar_point(p, q, -LG), bar_point(p, q, LG)]
    p, q = u.object_pose("bar")
    return [bar_point(p, q, -HG), bar_point(p, q, HG)]


def offsets(u, plan, task: str, arms=(0, 1)) -> dict[int, np.ndarray]:
    """Per arm: true grasp centre − its grasp point in the gripper frame (along, across the
    closing line, down) [m]."""
    pts = grasp_points(u, task)
    out = {}
    for a in arms:
        _, rot = u.ee_pose(a)
        g = rot @ plan.expert.r_grasp_ee[a].T  # gripper frame: y = closing line
        out[a] = g.T @ (u.tcp_position(a) - pts[a])
    return out


def episode(
    task: str,
    seed: int,
    log_every: int = 0,
    model: tuple = (),
    expert: bool = False,
    exact: bool = False,
) -> dict:
    import oat_envs
    from collect.session import VIRTUAL_CAMERA
    from collect.two_hands import SyntheticTwoHands
    from oat_envs.tasks.lift_box import tilt

    env = oat_envs.make(task)
    u = env.unwrapped
    model = OperatorModel(**dict(model))
    op = SyntheticTwoHands(
        env,
        VIRTUAL_CAMERA,
        scale=2.5,
        operator_model=model,
        intrinsics=VIRTUAL_CAMERA if exact else None,  # None: the uncalibrated focal guess
    )
    obs, _ = env.reset(seed=seed)
    op.reset(seed)
    plan = op.plan
    if expert:  # the scripted expert on the exact state; `plan` only lends it the accessors
        plan.expert = oat_envs.make_expert(env)
        plan.world = u
    phases, retries, closes = [], [], {}
    last, last_retries = None, 0
    ok, steps = False, env.spec.max_episode_steps
    for t in range(env.spec.max_episode_steps):
        action = plan.expert(obs) if expert else op.act(None)
        obs, _, _, _, info = env.step(action)
        name, r = plan.expert.phase_name, plan.expert.retries
        if r != last_retries:
            retries.append(last)  # the phase in which the retry was decided
            last_retries = r
        if name != last:
            phases.append((name, round(t / 30, 1)))
            if name.endswith("close"):  # each close phase's last start (after any hop)
                arm = 1 if name == "arm1_close" else 0
                arms = [0, 1] if name == "close" else [arm]
                d = {
                    a: (round(100 * float(e[1]), 1), round(100 * float(e[2]), 1))
                    for a, e in offsets(u, plan, task, arms).items()
                }
                closes[name] = d
        if log_every and (name != last or t % log_every == 0):
            obj = "box" if task == "LiftBox" else "bar"
            p_obj, q_obj = u.object_pose(obj)
            z, tl = 100 * p_obj[2], np.rad2deg(tilt(q_obj))
            line = f"{task} {seed} {t / 30:5.1f} {name:13s} r{r} z {z:4.1f} tilt {tl:4.1f}"
            hands = u.layout.unpack_arms(action)
            # what the operator sees, read without drawing on its perception noise (a logged
            # run must be the run it logs)
            rng = plan.perception.rng.bit_generator
            state = rng.state
            seen = offsets(plan.world, plan, task)  # the env itself with --expert
            rng.state = state
            for a, e in offsets(u, plan, task).items():
                h = float(np.ravel(hands[a][2])[0])
                line += (
                    f" | arm{a} ({100 * e[0]:+5.1f},{100 * e[1]:+5.1f},{100 * e[2]:+5.1f})"
                    f" seen across {100 * seen[a][1]:+5.1f}"
                    f" touch {int(u.hand_touches(obj, a))} ctrl {h:3.0f}"
                )
            print(line, file=sys.stderr, flush=True)
        last = name
        if info["is_success"]:
            ok, steps = True, t + 1
            break
    env.close()
    return dict(task=task, seed=seed, ok=ok, steps=steps, end=last, retries=retries,
                phases=phases, closes=closes)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", nargs="+", default=["LiftBox", "Handover"])
    ap.add_argument("--seeds", default="0-19")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--log-every", type=int, default=0, help="per-step lines every N steps")
    ap.add_argument("--expert", action="store_true", help="run the scripted expert instead")
    ap.add_argument("--model", nargs="*", default=[], metavar="KEY=VALUE",
                    help="OperatorModel settings, e.g. alignment_range_m=0")  # fmt: skip
    ap.add_argument("--intrinsics", choices=("guess", "exact"), default="guess",
                    help="the pipelines' focal: the uncalibrated guess (what a user without "
                    "--intrinsics has) or the virtual camera's own")  # fmt: skip
    a = ap.parse_args()
    model = tuple(field_overrides(ap, "--model", a.model, OperatorModel).items())
    exact = a.intrinsics == "exact"
    jobs = [
        (t, s, a.log_every, model, a.expert, exact) for s in seed_range(a.seeds) for t in a.task
    ]
    with ProcessPoolExecutor(max(1, a.workers)) as pool:
        results = []
        for r in pool.map(episode, *zip(*jobs, strict=True)):
            results.append(r)
            print(r, file=sys.stderr, flush=True)
    print(
        "| task | seed | success | time | phase at the end (stage) | retries decided in "
        "| grasp centre − grasp point at close, per arm (across, up) [cm] |"
    )
    print("| --- | ---: | --- | ---: | --- | --- | --- |")
    for r in results:
        stage = "—" if r["ok"] else f"{r['end']} ({STAGE.get(r['end'], '?')})"
        closes = "; ".join(
            f"{k}: " + ", ".join(f"arm{a} {v[0]:+.1f}/{v[1]:+.1f}" for a, v in d.items())
            for k, d in r["closes"].items()
        )
        print(f"| {r['task']} | {r['seed']} | {'yes' if r['ok'] else 'no'} | "
              f"{r['steps'] / 30:.1f} s | {stage} | {', '.join(map(str, r['retries'])) or '—'} "
              f"| {closes} |")  # fmt: skip
    for t in a.task:
        mine = [r for r in results if r["task"] == t]
        # a failed seed's stage: where its first retry was decided (a retry decided as the
        # next phase begins shows the phase before it), else where its time ran out
        fails = Counter(
            STAGE.get((r["retries"] or [r["end"]])[0], "?") for r in mine if not r["ok"]
        )
        print(f"\n{t}: {sum(r['ok'] for r in mine)}/{len(mine)}; failures by stage: {dict(fails)}")
        print(f"{t}: median time per phase over the successes [s]: {phase_times(mine)}")


def phase_times(results: list[dict]) -> dict[str, float]:
    """Per plan phase, the median over the successful episodes of the time spent in it (every
    visit summed; 0 where an episode never entered it), in the phases' first-seen order."""
    spent: list[dict[str, float]] = []
    for r in results:
        if not r["ok"]:
            continue
        s: dict[str, float] = {}
        ends = [t for _, t in r["phases"][1:]] + [r["steps"] / 30]
        for (name, t0), t1 in zip(r["phases"], ends, strict=True):
            s[name] = s.get(name, 0.0) + t1 - t0
        spent.append(s)
    names = dict.fromkeys(n for s in spent for n in s)
    return {n: round(float(np.median([s.get(n, 0.0) for s in spent])), 1) for n in names}


if __name__ == "__main__":
    main()
