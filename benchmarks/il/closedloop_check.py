"""Closed-loop check of a trained policy on one of its own training seeds: step the policy in
`gym_oat/<Task>-v0` from the demo's seed and print, side by side with the demo at the same
frame, what the policy sees (state difference, the gripper's joint) and what it does
(wrist offset, hand command). Where the rollout leaves the demo is where the recipe breaks.

    uv run python -m benchmarks.il.closedloop_check CHECKPOINT DATASET_ROOT [--episode 0]
        [--state-velocity] [--hand-state] [--steps 60]

CHECKPOINT is a `pretrained_model` folder of a `benchmarks.il.run` run (relative actions);
DATASET_ROOT the copy it trained on (its `oat_episodes.jsonl` gives the seed). The first
`--n-action-steps` actions of each predicted chunk are applied before the next prediction
(default 1: receding horizon).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint", type=Path, help="a pretrained_model folder")
    p.add_argument("dataset", type=Path, help="the dataset copy it trained on")
    p.add_argument("--episode", type=int, default=0)
    p.add_argument("--task", default="Stack-v0")
    p.add_argument("--state-velocity", action="store_true", help="the policy saw velocities")
    p.add_argument("--hand-state", action="store_true", help="the policy saw the hand's joints")
    p.add_argument("--steps", type=int, default=60, help="control steps to print")
    p.add_argument(
        "--n-action-steps",
        type=int,
        default=1,
        help="actions of each predicted chunk applied before the next prediction (1: receding "
        "horizon; lerobot-eval applies the policy's own n_action_steps)",
    )
    a = p.parse_args(argv)
    if not (a.checkpoint / "model.safetensors").is_file():
        raise SystemExit(f"closedloop_check: no model.safetensors in {a.checkpoint}")
    log = a.dataset / "oat_episodes.jsonl"
    if not log.is_file():
        raise SystemExit(f"closedloop_check: no oat_episodes.jsonl in {a.dataset}")
    import gymnasium as gym
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    import gym_oat  # noqa: F401  (registers gym_oat/<Task>-v0)
    from benchmarks.il.failures import policy_actor
    from benchmarks.il.inspect_demos import load
    from gym_oat.state import hand_state_names, policy_state_names

    policy = ACTPolicy.from_pretrained(a.checkpoint)
    if not 1 <= a.n_action_steps <= policy.config.chunk_size:
        raise SystemExit(
            f"closedloop_check: --n-action-steps must be 1..{policy.config.chunk_size} "
            f"(the policy's chunk size)"
        )
    policy.config.n_action_steps = a.n_action_steps
    policy.eval()
    policy.reset()
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(a.checkpoint))
    d = load(a.dataset)
    rows = [json.loads(x) for x in log.read_text().splitlines() if x.strip()]
    seeds = [r["seed"] for r in rows if r["kept"]]
    m = d["episode_index"] == a.episode
    if not m.any():
        raise SystemExit(f"closedloop_check: no episode {a.episode} in {a.dataset}")
    states, actions = d["observation.state"][m], d["action"][m]
    env = gym.make(
        f"gym_oat/{a.task}",
        obs_type="state",
        action_mode="relative",
        state_velocity=a.state_velocity,
        hand_state=a.hand_state,
    )
    u = env.unwrapped
    names = list(u.agent_pos_names)  # the recorded state; the policy's is `labels`
    grip = names.index(hand_state_names(u.robot.name)[0])
    hand = None if a.hand_state else hand_state_names(u.robot.name)
    labels = policy_state_names(names, hand, a.state_velocity)
    if len(labels) != states.shape[1]:
        raise SystemExit(
            f"closedloop_check: the dataset's state has {states.shape[1]} elements, the env's "
            f"{len(labels)}: give the --state-velocity / --hand-state the run trained with"
        )
    actor = policy_actor(policy, pre, post)
    obs, _ = env.reset(seed=seeds[a.episode])
    for t in range(a.steps):
        act = actor(obs)
        k = min(t, len(actions) - 1)
        diff = np.abs(obs["agent_pos"] - states[k])
        i = int(diff.argmax())
        gq = u.agent_pos()[grip]
        print(
            f"t{t:3d} |state-demo| max {diff.max():.3f} ({labels[i]})"
            f" | offset mm {np.round(act[:3] * 1000).astype(int)} demo "
            f"{np.round(actions[k, :3] * 1000).astype(int)} | hand {act[-1]:.0f} demo "
            f"{actions[k, -1]:.0f} | gripper q {gq:.2f}"
        )
        obs, _, term, trunc, info = env.step(act)
        if info.get("is_success") or term or trunc:
            print(f"ended at t{t}: success {bool(info.get('is_success'))}")
            break
    return 0


if __name__ == "__main__":
    sys.exit(main())
