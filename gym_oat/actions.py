"""Action modes for policies: what a policy's action means to `gym_oat/<Task>-v0`.

- `absolute` (what `collect` records): [wrist position (3, m, robot base frame), rotation (6),
  hand ctrl (n)], the env's own action.
- `relative`: the same, but the wrist position is an offset [m] from the end effector's current
  position (`observation.state`'s `ee.x`, `ee.y`, `ee.z`, read when the action is applied);
  rotation and hand stay absolute. With two arms, each arm's block (`arm0.wrist_x` ...) is
  relative to its own end effector (`arm0.ee.x` ...). A policy trained on `to_relative` data
  must be evaluated with `--env.action_mode=relative`.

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
MAX_OFFSET = 0.5  # m, action_space bound of a relative position


def to_relative(
    action: NDArray, state: NDArray, index: list[int], positions: list[slice] | None = None
) -> NDArray:
    """(…, 9 + n) absolute actions -> relative, given the states (…, m) they were taken in.
    Several arms: `positions` are the action's wrist-position slices (`ee_pos_slices`), in
    the order of `index`'s arms (`gym_oat.state.ee_position_index(names, arms)`)."""
    out = np.array(action, dtype=np.float32, copy=True)
    state = np.asarray(state)
    positions = positions or [slice(0, 3)]
    if len(index) != 3 * len(positions):
        raise ValueError(f"{len(index)} state indices for {len(positions)} arms' positions")
    for k, s in enumerate(positions):
        out[..., s] -= state[..., index[3 * k : 3 * k + 3]]
    return out


def ee_pos_slices(layout: Any) -> list[slice]:
    """The wrist-position slice of each arm's block of the action (`<arm>/ee_pos`)."""
    return [s for k, s in layout.blocks.items() if k.endswith("/ee_pos")]


class RelativePosition(gym.ActionWrapper):
    """Adds each arm's end-effector position to its block's wrist position."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        box = env.action_space
        low, high = box.low.copy(), box.high.copy()
        self._slices = ee_pos_slices(env.unwrapped.layout)
        for s in self._slices:
            low[s], high[s] = -MAX_OFFSET, MAX_OFFSET
        self.action_space = type(box)(
            low=low, high=high, dtype=box.dtype, rotation_slices=box.rotation_slices
        )

    @property
    def task_description(self) -> str:  # read by lerobot-eval through VectorEnv.call
        return self.env.unwrapped.task_description

    def action(self, action: NDArray) -> NDArray:
        a = np.array(action, dtype=np.float64, copy=True)
        if a.shape[-1:] != self.env.action_space.shape:
            return a  # the env's own check gives the message
        u = self.env.unwrapped
        for arm, s in enumerate(self._slices):
            a[s] += u.ee_pose(arm)[0]
        return a.astype(np.float32)


def make_env(
    task: str,
    action_mode: str = "absolute",
    state_velocity: bool = False,
    hand_state: bool = True,
    object_relative: bool = False,
    **kwargs: Any,
) -> gym.Env:
    """The env for `task` with actions in `action_mode` (the gym_oat/<Task>-v0 entry point):
    `OatEnv` for a one-arm task, `BimanualEnv` for a two-arm one (the task's `TaskEntry`
    decides, as for `oat_envs/<Task>-v0`); `agent_pos` as `gym_oat.state` lays it out for a
    policy: `hand_state=False` leaves the hand's joints out, `state_velocity` appends
    velocities, `object_relative` the objects' positions minus the ee's."""
    from gymnasium.envs.registration import load_env_creator

    import oat_envs
    from gym_oat.state import PolicyState

    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; valid: {list(ACTION_MODES)}")
    env = load_env_creator(oat_envs.TASKS.resolve(task).entry_point)(task=task, **kwargs)
    if state_velocity or not hand_state or object_relative:
        env = PolicyState(env, hand_state, state_velocity, object_relative)
    return env if action_mode == "absolute" else RelativePosition(env)
