"""The task registry, the one place task names come from: `TASKS[name] -> TaskEntry`.

Each entry pairs a `Task` with its scripted expert (both in `oat_envs/tasks/<task>.py`) and
derives the names everyone else uses: the Gymnasium id (`oat_envs/<Name>-v0`, registered by
`import oat_envs`; `gym_oat/<Name>-v0` for LeRobot) and the command-line name (`take-knife`,
`collect --task`, benchmarks). Adding a task = one module + one line in `TASKS` below.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import gymnasium as gym

from oat_envs.tasks.base import PlacementSampler, Scene, Task
from oat_envs.tasks.bimanual import BimanualExpert
from oat_envs.tasks.expert import ScriptedExpert
from oat_envs.tasks.handover import HandoverExpert, HandoverTask
from oat_envs.tasks.lift_box import LiftBoxExpert, LiftBoxTask
from oat_envs.tasks.pick_place import PickPlaceExpert, PickPlaceTask
from oat_envs.tasks.stack import StackExpert, StackTask
from oat_envs.tasks.take_knife import TakeKnifeExpert, TakeKnifeTask


@dataclass(frozen=True)
class TaskEntry:
    """One registered task: its `Task` class and its scripted expert's class."""

    task: type[Task]
    expert: type[ScriptedExpert] | type[BimanualExpert]

    @property
    def name(self) -> str:
        """The task's name, e.g. "TakeKnife" (`Task.name`)."""
        return self.task.name

    @property
    def slug(self) -> str:
        """The command-line name, e.g. "take-knife"."""
        return re.sub(r"(?<!^)(?=[A-Z])", "-", self.task.name).lower()

    @property
    def env_id(self) -> str:
        return f"oat_envs/{self.task.name}-v0"

    @property
    def n_arms(self) -> int:
        """How many arms the task needs (`Task.n_arms`): 1 -> `OatEnv`, 2 -> `BimanualEnv`."""
        return self.task.n_arms

    @property
    def entry_point(self) -> str:
        """The env class Gymnasium builds for the task."""
        if self.n_arms == 1:
            return "oat_envs.env:OatEnv"
        return "oat_envs.bimanual_env:BimanualEnv"

    @property
    def horizon_s(self) -> float:
        """The episode time limit [s]."""
        return self.task.horizon_s

    @property
    def description(self) -> str:
        return self.task.description


class TaskRegistry(Mapping[str, TaskEntry]):
    """Read-only name -> TaskEntry; unknown names raise listing the valid ones."""

    def __init__(self, entries: tuple[TaskEntry, ...]) -> None:
        self._entries = {e.name: e for e in entries}

    def __getitem__(self, name: str) -> TaskEntry:
        if name not in self._entries:
            raise KeyError(f"unknown task {name!r}; valid tasks: {sorted(self._entries)}")
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def with_arms(self, n_arms: int) -> dict[str, TaskEntry]:
        """{name: entry} of the tasks for `n_arms` arms, in registry order."""
        return {k: e for k, e in self._entries.items() if e.n_arms == n_arms}

    @property
    def slugs(self) -> dict[str, TaskEntry]:
        """{command-line name ("take-knife"): entry}, in registry order."""
        return {e.slug: e for e in self._entries.values()}

    def resolve(self, name: str) -> TaskEntry:
        """The entry for a task name ("TakeKnife") or command-line name ("take-knife");
        ValueError listing both kinds of valid names otherwise."""
        entry = self._entries.get(name) or self.slugs.get(name)
        if entry is None:
            raise ValueError(
                f"unknown task {name!r}; valid tasks: {sorted(self._entries)} "
                f"(or on the command line {sorted(self.slugs)})"
            )
        return entry


TASKS = TaskRegistry(
    (
        TaskEntry(PickPlaceTask, PickPlaceExpert),
        TaskEntry(TakeKnifeTask, TakeKnifeExpert),
        TaskEntry(StackTask, StackExpert),
        TaskEntry(HandoverTask, HandoverExpert),
        TaskEntry(LiftBoxTask, LiftBoxExpert),
    )
)


def make_task(name: str) -> Task:
    """A fresh Task by name; ValueError listing the valid names otherwise."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; valid tasks: {sorted(TASKS)}")
    return TASKS[name].task()


def make_expert(env: gym.Env) -> ScriptedExpert | BimanualExpert:
    """The scripted expert for `env`'s task (any robot): a callable obs -> action."""
    name = env.unwrapped.task.name
    if name not in TASKS:
        raise ValueError(f"no expert for task {name!r}; experts exist for {sorted(TASKS)}")
    return TASKS[name].expert(env)


__all__ = [
    "TASKS",
    "PlacementSampler",
    "Scene",
    "Task",
    "TaskEntry",
    "TaskRegistry",
    "make_expert",
    "make_task",
]
