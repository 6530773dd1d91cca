"""Where a trained policy's rollouts fail: each held-out episode classified by the last stage
it reached, from the simulator's own object poses (not the policy's view):

    uv run python -m benchmarks.il.failures RUN_DIR [--step 3000] [--episodes 20]
        [--training-seeds]    (on the demos' own seeds: can the policy redo its training episodes?)

RUN_DIR is a `benchmarks.il.run` run folder (`<work>/runs/<name>`; its `recipe.json` gives the
task, the state layout and action mode it trained with). The rollouts are the ones
`lerobot-eval` makes (the same env, seeds `--seed`.., the policy's own `n_action_steps` or
`--n-action-steps`),
stepped here so that every step's poses can be read. Stages, in order, per task ("the object"
is cube A on Stack, the cube on PickPlace, the knife on TakeKnife):

    reach    the tcp came within REACH_M of the object's centre
    grasp    the object rose LIFT_M above its resting height while the hand touched it
    carry    Stack: cube A (held) within CARRY_M laterally of B's centre, above B's top;
             PickPlace: the cube (held) over the bin's inner square (the task's own margin)
    lift     TakeKnife: the knife held by its handle at the task's LIFT_HEIGHT
    place    Stack: A rests on B (the task's `a_on_b`); PickPlace: in the bin (`in_bin`)
    success  the task's own success (released and still, or held, for its hold)

A failure is reported as the stage after the last one reached (e.g. "grasp" = reached the object
but never lifted it), with the episode's seed, so a seed can be traced with `closedloop_check`.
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


def _stack_carried(u, pa) -> bool:
    pb = u.object_pose("cube_b")[0]
    return float(np.hypot(pa[0] - pb[0], pa[1] - pb[1])) < CARRY_M and pa[2] > pb[2]


def _over_bin(u, pa) -> bool:
    from oat_envs.tasks.pick_place import BIN_INNER_HALF

    return bool(np.all(np.abs(pa[:2] - u.task.bin_position(u)[:2]) < BIN_INNER_HALF - 0.01))


def _knife_up(u, pa) -> bool:
    from oat_envs.tasks.take_knife import LIFT_HEIGHT

    return u.task.lift(u) >= LIFT_HEIGHT and u.task.held_by_handle(u)


def _a_on_b(u, pa) -> bool:
    return u.task.a_on_b(u)


def _in_bin(u, pa) -> bool:
    return u.task.in_bin(u)


# Per task: the object, then the stages after "grasp" before "success", in order, each with its
# test (the scene, the object's position) and whether the hand must hold the object for it.
TASK_STAGES = {
    "Stack-v0": ("cube_a", (("carry", _stack_carried, True), ("place", _a_on_b, False))),
    "PickPlace-v0": ("object", (("carry", _over_bin, True), ("place", _in_bin, False))),
    "TakeKnife-v0": ("knife", (("lift", _knife_up, True),)),
}


def stages(task_id: str) -> tuple[str, ...]:
    return ("reach", "grasp", *(n for n, _, _ in TASK_STAGES[task_id][1]), "success")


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
    """One episode of `act` (obs -> action, with a `reset()`) in `env` (a gym_oat single-arm
    task); returns (the first stage NOT reached, or "done", per-episode figures)."""
    u = env.unwrapped
    task_id = env.spec.id.split("/")[-1]
    obj, middle = TASK_STAGES[task_id]
    names = stages(task_id)
    obs, _ = env.reset(seed=seed)
    act.reset()
    z_rest = float(u.object_pose(obj)[0][2])
    reached = dict.fromkeys(names, False)
    min_reach = np.inf
    max_lift = 0.0
    steps = 0
    lo, hi = np.asarray(u.robot.grasp.open_ctrl, float), np.asarray(u.robot.grasp.close_ctrl, float)
    span = np.where(np.abs(hi - lo) > 1e-9, hi - lo, 1.0)
    hand = u.robot.action_layout.hand
    close_offset = None
    while True:
        steps += 1
        action = act(obs)
        closed = float(np.mean((action[hand] - lo) / span))  # 0 open .. 1 closed, as commanded
        if closed > 0.5 and close_offset is None:
            # the first close: where the grasp centre was against the object, the moment the
            # hand was told to close (lateral, then height above the object's centre)
            off = u.tcp_position() - u.object_pose(obj)[0]
            close_offset = (float(np.hypot(off[0], off[1])), float(off[2]))
        obs, _, term, trunc, info = env.step(action)
        pa = u.object_pose(obj)[0]
        d = float(np.linalg.norm(u.tcp_position() - pa))
        min_reach = min(min_reach, d)
        lift = float(pa[2]) - z_rest
        max_lift = max(max_lift, lift)
        held = u.hand_touches(obj)
        lifted = held and lift > LIFT_M
        reached["reach"] |= d < REACH_M or lifted  # an off-centre grasp reached it too
        reached["grasp"] |= lifted
        before = "grasp"
        for name, test, needs_hold in middle:
            reached[name] |= reached[before] and (held or not needs_hold) and bool(test(u, pa))
            before = name
        reached["success"] |= bool(info.get("is_success"))
        if term or trunc or reached["success"]:
            break
    first_missed = next((s for s in names if not reached[s]), "done")
    # How the episode ended for the hand: its last command (`closed`: 2F-85 ctrl / 255), and
    # whether it still touched the object.
    return first_missed, {
        "min_reach_mm": 1e3 * min_reach,
        "max_lift_mm": 1e3 * max_lift,
        "hand_closed_at_end": closed,
        "touching_at_end": bool(u.hand_touches(obj)),
        "steps": steps,
        "close_offset_mm": None if close_offset is None else tuple(1e3 * x for x in close_offset),
    }


def run_task(recipe: dict, ckpt: Path) -> str:
    """The gym_oat task id a run trained for: its recipe's `task` (runs from this version on),
    else the task slug that `benchmarks.il.run` puts first in its dataset's folder name."""
    from benchmarks.il.run import TASK_IDS

    slug = recipe.get("task")
    if slug is None:
        data = json.loads((ckpt / "train_config.json").read_text())["dataset"]
        name = Path(data["root"]).name
        slug = next((t for t in TASK_IDS if name.startswith(t + "_")), None)
        if slug is None:
            raise SystemExit(f"failures: cannot tell the task of dataset {name}: give --task")
    return TASK_IDS[slug]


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
    p.add_argument(
        "--task",
        choices=sorted(TASK_STAGES),
        default=None,
        help="gym_oat task id (default: the run's own task, from its recipe or its dataset)",
    )
    p.add_argument(
        "--n-action-steps",
        type=int,
        default=None,
        help="actions of each chunk run before re-planning (default: the checkpoint's own; "
        "what `benchmarks.il.run --eval-arg n_action_steps=N` gives lerobot-eval)",
    )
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
    task_id = a.task or run_task(recipe, ckpt)
    config = json.loads((ckpt / "config.json").read_text())
    policy = get_policy_class(config["type"]).from_pretrained(ckpt)
    if a.n_action_steps is not None:
        c = policy.config  # ACT predicts chunk_size actions, Diffusion horizon - n_obs_steps + 1
        most = c.chunk_size if hasattr(c, "chunk_size") else c.horizon - c.n_obs_steps + 1
        if not 1 <= a.n_action_steps <= most:
            raise SystemExit(f"failures: --n-action-steps must be 1..{most} for this policy")
        c.n_action_steps = a.n_action_steps
    policy.eval()
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(ckpt))
    env = gym.make(
        f"gym_oat/{task_id}",
        obs_type="state",
        action_mode=recipe["actions"],
        state_velocity=recipe["state_velocity"],
        hand_state=recipe["hand_state"],
        object_relative=recipe.get("object_relative", False),
    )
    actor = policy_actor(policy, pre, post)
    names = stages(task_id)
    counts = dict.fromkeys((*names, "done"), 0)
    print(
        f"{task_id}, checkpoint {ckpt.parent.name}, seeds {seeds[0]}..{seeds[-1]}, "
        f"{policy.config.n_action_steps} actions run per chunk"
    )
    print(
        "| seed | failed at | closest tcp to the object [mm] | highest lift of it [mm] "
        "| tcp at the first close: lateral / height [mm] "
        "| hand at the end (0 open, 1 closed) | touching the object at the end |"
    )
    print("| ---: | --- | ---: | ---: | ---: | ---: | --- |")
    for seed in seeds:
        missed, fig = rollout(actor, env, seed)
        counts[missed] += 1
        off = fig["close_offset_mm"]
        print(
            f"| {seed} | {missed if missed != 'done' else '(success)'} | "
            f"{fig['min_reach_mm']:.0f} | {fig['max_lift_mm']:.0f} | "
            f"{'never closed' if off is None else f'{off[0]:.0f} / {off[1]:+.0f}'} | "
            f"{fig['hand_closed_at_end']:.2f} | {'yes' if fig['touching_at_end'] else 'no'} |",
            flush=True,
        )
    env.close()
    print()
    print("| failed at | episodes |")
    print("| --- | ---: |")
    for s in names:
        print(f"| {s} | {counts[s]} |")
    print(f"| (success) | {counts['done']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
