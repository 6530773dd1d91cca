"""OAT Gymnasium environments: pick-place, take-knife and stack, for several arm + hand robots.

`import oat_envs` registers `oat_envs/<Task>-v0` for every task in `oat_envs.tasks.TASKS`
(PickPlace, TakeKnife, Stack). See `oat_envs/robots/README.md` for the robots and the
conventions, `docs/architecture.md` for the packages.
"""

from __future__ import annotations

import gymnasium as gym

from oat_envs.action import ActionLayout, ArmActionLayout
from oat_envs.robots import DEFAULT_ROBOT, ROBOTS, RobotSpec
from oat_envs.tasks import TASKS, make_expert, make_task

CONTROL_HZ = 30

ENV_IDS: dict[str, str] = {name: entry.env_id for name, entry in TASKS.items()}


def _register() -> None:
    for name, env_id in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="oat_envs.env:OatEnv",
            kwargs={"task": name},
            max_episode_steps=int(round(TASKS[name].horizon_s * CONTROL_HZ)),
        )


_register()


def make(task: str, robot: str = DEFAULT_ROBOT, **kwargs) -> gym.Env:
    """`gym.make` for a task name ("Stack") or command-line name ("take-knife"); ValueError
    listing the valid tasks / robots."""
    entry = TASKS.resolve(task)
    ROBOTS.get_spec(robot)
    return gym.make(entry.env_id, robot=robot, **kwargs)


__all__ = [
    "CONTROL_HZ",
    "ActionLayout",
    "ArmActionLayout",
    "ENV_IDS",
    "ROBOTS",
    "TASKS",
    "RobotSpec",
    "make",
    "make_expert",
    "make_task",
]
