"""OAT Gymnasium environments: pick-place, take-knife and stack, for several arm + hand robots.

`import oat_envs` registers `oat_envs/PickPlace-v0`, `oat_envs/TakeKnife-v0` and
`oat_envs/Stack-v0`. See `oat_envs/robots/README.md` for the robots and the conventions.
"""

from __future__ import annotations

import gymnasium as gym

from oat_envs.robots import DEFAULT_ROBOT, ROBOTS, RobotSpec
from oat_envs.tasks import TASKS, make_task

CONTROL_HZ = 30

ENV_IDS: dict[str, str] = {name: f"oat_envs/{name}-v0" for name in TASKS}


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
    """`gym.make` for a task name ("Stack", ...); ValueError listing valid tasks/robots."""
    if task not in ENV_IDS:
        raise ValueError(f"unknown task {task!r}; valid tasks: {sorted(ENV_IDS)}")
    ROBOTS.get_spec(robot)
    return gym.make(ENV_IDS[task], robot=robot, **kwargs)


from oat_envs.experts import make_expert  # noqa: E402

__all__ = [
    "CONTROL_HZ",
    "ENV_IDS",
    "ROBOTS",
    "TASKS",
    "RobotSpec",
    "make",
    "make_expert",
    "make_task",
]
