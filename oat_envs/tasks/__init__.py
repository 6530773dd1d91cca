"""Task registry: name -> Task class."""

from __future__ import annotations

from oat_envs.tasks.base import PlacementSampler, Task
from oat_envs.tasks.pick_place import PickPlaceTask
from oat_envs.tasks.stack import StackTask
from oat_envs.tasks.take_knife import TakeKnifeTask

TASKS: dict[str, type[Task]] = {
    "PickPlace": PickPlaceTask,
    "TakeKnife": TakeKnifeTask,
    "Stack": StackTask,
}


def make_task(name: str) -> Task:
    """A fresh Task by name; ValueError listing the valid names otherwise."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; valid tasks: {sorted(TASKS)}")
    return TASKS[name]()


__all__ = ["TASKS", "PlacementSampler", "Task", "make_task"]
