"""Shared fixtures for the oat_envs tests (rendering via EGL)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402

import oat_envs  # noqa: E402

ROBOT_NAMES = tuple(oat_envs.ROBOTS)
TASK_NAMES = tuple(oat_envs.TASKS.with_arms(1))  # two-arm tasks: test_bimanual.py


@pytest.fixture(scope="module")
def env_cache():
    """Build each (task, robot, kwargs) env once per module; close them at the end."""
    cache: dict = {}

    def get(task: str, robot: str, **kwargs):
        key = (task, robot, tuple(sorted(kwargs.items())))
        if key not in cache:
            cache[key] = gym.make(oat_envs.ENV_IDS[task], robot=robot, **kwargs)
        return cache[key]

    yield get
    for env in cache.values():
        env.close()
