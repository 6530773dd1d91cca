"""OAT Gymnasium environments: pick-place, take-knife and stack, for several arm + hand robots,
and the two-arm handover and lift-box.

`import oat_envs` registers `oat_envs/<Task>-v0` for every task in `oat_envs.tasks.TASKS`
(PickPlace, TakeKnife, Stack; Handover and LiftBox with two arms, `BIMANUAL_ROBOTS`). See
`oat_envs/robots/README.md` for the robots and the conventions, `docs/architecture.md` for
the packages.
"""

from __future__ import annotations

import gymnasium as gym

from oat_envs.action import ActionLayout, ArmActionLayout
from oat_envs.robots import (
    BIMANUAL_ROBOTS,
    DEFAULT_BIMANUAL_ROBOT,
    DEFAULT_ROBOT,
    ROBOTS,
    RobotSpec,
)
from oat_envs.tasks import TASKS, make_expert, make_task

CONTROL_HZ = 30

ENV_IDS: dict[str, str] = {name: entry.env_id for name, entry in TASKS.items()}


def _register() -> None:
    for name, env_id in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=TASKS[name].entry_point,
            kwargs={"task": name},
            max_episode_steps=int(round(TASKS[name].horizon_s * CONTROL_HZ)),
        )


_register()


def make(task: str, robot: str | None = None, **kwargs) -> gym.Env:
    """`gym.make` for a task name ("Stack") or command-line name ("take-knife"); ValueError
    listing the valid tasks / robots. `robot` defaults to `DEFAULT_ROBOT` for one-arm tasks,
    `DEFAULT_BIMANUAL_ROBOT` for two-arm ones."""
    entry = TASKS.resolve(task)
    registry = ROBOTS if entry.n_arms == 1 else BIMANUAL_ROBOTS
    robot = robot or (DEFAULT_ROBOT if entry.n_arms == 1 else DEFAULT_BIMANUAL_ROBOT)
    registry.get_spec(robot)
    return gym.make(entry.env_id, robot=robot, **kwargs)


__all__ = [
    "CONTROL_HZ",
    "ActionLayout",
    "ArmActionLayout",
    "BIMANUAL_ROBOTS",
    "ENV_IDS",
    "ROBOTS",
    "TASKS",
    "RobotSpec",
    "make",
    "make_expert",
    "make_task",
]
