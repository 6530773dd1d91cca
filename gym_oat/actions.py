"""Action modes for policies: what a policy's action means to `gym_oat/<Task>-v0`.

- `absolute` (what `collect` records): [wrist position (3, m, robot base frame), rotation (6),
  hand ctrl (n)], the env's own action.
- `relative`: the same, but the wrist position is an offset [m] from the end effector's current
  position (`observation.state`'s `ee.x`, `ee.y`, `ee.z`, read when the action is applied);
  rotation and hand stay absolute. A policy trained on `to_relative` data must be evaluated
  with `--env.action_mode=relative`.

Why: the demos' absolute targets span the workspace (std ~10 cm), so a policy's normalised L1
error is centimetres where a grasp needs millimetres; the offset to the current pose spans a
few centimetres (the operator's lead over the arm), and the same normalised error is
millimetres.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

ACTION_MODES: tuple[str, ...] = ("absolute", "relative")
EE_POSITION_NAMES = ("ee.x", "ee.y", "ee.z")  # in the env's agent_pos / observation.state
MAX_OFFSET = 0.5  # m, action_space bound of a relative position


def ee_position_index(state_names: list[str] | tuple[str, ...]) -> list[int]:
    """Indices of ee.x, ee.y, ee.z in the state vector named `state_names`."""
    missing = [n for n in EE_POSITION_NAMES if n not in state_names]
    if missing:
        raise ValueError(f"state has no {missing}; names: {list(state_names)}")
    return [list(state_names).index(n) for n in EE_POSITION_NAMES]


def to_relative(action: NDArray, state: NDArray, index: list[int]) -> NDArray:
    """(…, 9 + n) absolute actions -> relative, given the states (…, m) they were taken in."""
    out = np.array(action, dtype=np.float32, copy=True)
    out[..., :3] -= np.asarray(state)[..., index]
    return out


class RelativePosition(gym.ActionWrapper):
    """Adds the end effector's current position to the action's wrist position."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        box = env.action_space
        low, high = box.low.copy(), box.high.copy()
        low[:3], high[:3] = -MAX_OFFSET, MAX_OFFSET
        self.action_space = type(box)(low=low, high=high, dtype=box.dtype)

    @property
    def task_description(self) -> str:  # read by lerobot-eval through VectorEnv.call
        return self.env.unwrapped.task_description

    def action(self, action: NDArray) -> NDArray:
        a = np.array(action, dtype=np.float64, copy=True)
        if a.shape[-1:] != self.env.action_space.shape:
            return a  # the env's own check gives the message
        a[:3] += self.env.unwrapped.ee_pose()[0]
        return a.astype(np.float32)


def make_env(task: str, action_mode: str = "absolute", **kwargs: Any) -> gym.Env:
    """The env for `task` with actions in `action_mode` (the gym_oat/<Task>-v0 entry point)."""
    from oat_envs.env import OatEnv

    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; valid: {list(ACTION_MODES)}")
    env = OatEnv(task=task, **kwargs)
    return env if action_mode == "absolute" else RelativePosition(env)
