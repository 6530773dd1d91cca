"""Where a trained stack policy's rollouts fail: each held-out episode classified by the last
stage it reached, from the simulator's own object poses (not the policy's view):

    uv run python -m benchmarks.il.failures RUN_DIR [--step 3000] [--episodes 20]
        [--training-seeds]    (on the demos' own seeds: can the policy redo its training episodes?)

RUN_DIR is a `benchmarks.il.run` run folder (`<work>/runs/<name>`; its `recipe.json` gives the
state layout and action mode it trained with). The rollouts are the ones `lerobot-eval` makes
(the same env, seeds `--seed`.., the policy's own `n_action_steps`), stepped here so that every
step's poses can be read. Stages, in order (cube A is the one to pick, B the base):

    reach    the tcp came within REACH_M of cube A's centre
    grasp    cube A rose LIFT_M above its resting height while the hand touched it
    carry    cube A (held) came within CARRY_M laterally of B's centre, above B's top
    place    cube A rested on B (the task's own `a_on_b`)
    success  the task's success (A on B, released, still, for its hold)

A failure is reported as the stage after the last one reached (e.g. "grasp" = reached A but
never lifted it), with the episode's seed, so a seed can be traced with `closedloop_check`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REACH_M = 0.03
LIFT_M = 0.02
CARRY_M = 0.02
STAGES = ("reach", "grasp", "carry", "place", "success")


def policy_actor(policy, pre, post):
    """obs -> action of a LeRobot policy (its own action queue: `n_action_steps` per chunk)."""
    import torch

    def act(obs: dict) -> np.ndarray:
        batch = pre(
            {
                "observation.state": torch.tensor(obs["agent_pos"][None], dtype=torch.float32),
                "observation.environment_state": torch.tensor(
                    obs["environment_state"][None], dtype=torch.float32
                ),
            }
        )
        with torch.no_grad():
            return post(policy.select_action(batch))[0].numpy()

    act.reset = policy.reset
    return act


def rollout(act, env, seed: int) -> tuple[str, dict]:
    """One episode of `act` (obs -> action, with a `reset()`) in the stack env `env`; returns
    (the first stage NOT reached, or "done", per-episode figures)."""
    u = env.unwrapped
    task = u.task
    obs, _ = env.reset(seed=seed)
    act.reset()
    z_rest = float(u.object_pose("cube_a")[0][2])
    reached = dict.fromkeys(STAGES, False)
    min_reach = np.inf
    max_lift = 0.0
    while True:
        obs, _, term, trunc, info = env.step(act(obs))
        pa = u.object_pose("cube_a")[0]
        pb = u.object_pose("cube_b")[0]
        d = float(np.linalg.norm(u.tcp_position() - pa))
        min_reach = min(min_reach, d)
        reached["reach"] |= d < REACH_M
        lift = float(pa[2]) - z_rest
        max_lift = max(max_lift, lift)
        held = u.hand_touches("cube_a")
        reached["grasp"] |= reached["reach"] and held and lift > LIFT_M
        lateral = float(np.hypot(pa[0] - pb[0], pa[1] - pb[1]))
        reached["carry"] |= reached["grasp"] and held and lateral < CARRY_M and pa[2] > pb[2]
        reached["place"] |= reached["carry"] and task.a_on_b(u)
        reached["success"] |= bool(info.get("is_success"))
        if term or trunc or reached["success"]:
            break
    first_missed = next((s for s in STAGES if not reached[s]), "done")
    return first_missed, {"min_reach_mm": 1e3 * min_reach, "max_lift_mm": 1e3 * max_lift}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("run", type=Path, help="a benchmarks.il.run run folder (<work>/runs/<name>)")
    p.add_argument("--step", type=int, default=None, help="checkpoint step (default: last)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=100_000, help="first seed (held-out by default)")
    p.add_argument(
        "--training-seeds",
        action="store_true",
        help="roll out on the seeds of the policy's own demos instead (the first --episodes of "
        "them, in dataset order): a fit check, not a result",
    )
    p.add_argument("--task", default="Stack-v0", help="gym_oat task id (stack stages only)")
    a = p.parse_args(argv)
    recipe_path = a.run / "recipe.json"
    if not recipe_path.is_file():
        raise SystemExit(f"failures: no recipe.json in {a.run}: give a benchmarks.il.run folder")
    recipe = json.loads(recipe_path.read_text())
    if recipe.get("obs", "state") != "state":
        raise SystemExit("failures: state-based runs only (this run trained on pixels)")
    folder = f"{a.step:06d}" if a.step else "last"
    ckpt = a.run / "train" / "checkpoints" / folder / "pretrained_model"
    if not (ckpt / "model.safetensors").is_file():
        raise SystemExit(f"failures: no checkpoint at {ckpt}")
    import gymnasium as gym
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    import gym_oat  # noqa: F401  (registers gym_oat/<Task>-v0)

    seeds = list(range(a.seed, a.seed + a.episodes))
    if a.training_seeds:  # the demos this checkpoint trained on, as collect logged their seeds
        from benchmarks.il.run import kept_seeds

        data = json.loads((ckpt / "train_config.json").read_text())["dataset"]
        kept = kept_seeds(Path(data["root"]))
        seeds = [kept[i] for i in (data.get("episodes") or range(len(kept)))][: a.episodes]
    config = json.loads((ckpt / "config.json").read_text())
    policy = get_policy_class(config["type"]).from_pretrained(ckpt)
    policy.eval()
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(ckpt))
    env = gym.make(
        f"gym_oat/{a.task}",
        obs_type="state",
        action_mode=recipe["actions"],
        state_velocity=recipe["state_velocity"],
        hand_state=recipe["hand_state"],
    )
    actor = policy_actor(policy, pre, post)
    counts = dict.fromkeys((*STAGES, "done"), 0)
    print("| seed | failed at | closest tcp to A [mm] | highest lift of A [mm] |")
    print("| ---: | --- | ---: | ---: |")
    for seed in seeds:
        missed, fig = rollout(actor, env, seed)
        counts[missed] += 1
        print(
            f"| {seed} | {missed if missed != 'done' else 'success'} | "
            f"{fig['min_reach_mm']:.0f} | {fig['max_lift_mm']:.0f} |",
            flush=True,
        )
    env.close()
    print()
    print("| failed at | episodes |")
    print("| --- | ---: |")
    for s in STAGES:
        print(f"| {s} | {counts[s]} |")
    print(f"| (success) | {counts['done']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
