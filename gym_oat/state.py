"""State velocities for policies: `agent_pos` extended with finite-difference velocities.

The recorded `observation.state` holds positions only (joint angles, ee pose). A policy that
sees one observation cannot tell a moving arm from a resting one at the same pose, yet a
relative action (the operator's lead over the arm) is roughly velocity x latency. With
`state_velocity=True`, `gym_oat/<Task>-v0` appends to `agent_pos`

    v_t = (s_t - s_{t-1}) / control_dt   (v_0 = 0 at reset)

for every state element except the ee quaternion (whose finite differences say nothing a
joint velocity does not), named `<name>.vel`. `with_velocity` computes the same from one
recorded episode's states, so a dataset copy (`benchmarks.il.prepare.training_copy`) and the
env agree exactly.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

QUATERNION_SUFFIXES = (".qw", ".qx", ".qy", ".qz")


def velocity_index(state_names: list[str] | tuple[str, ...]) -> list[int]:
    """Indices of the state elements that get a velocity (all but the quaternions')."""
    return [i for i, n in enumerate(state_names) if not n.endswith(QUATERNION_SUFFIXES)]


def velocity_names(state_names: list[str] | tuple[str, ...]) -> list[str]:
    """The names of the appended velocities, in order."""
    return [f"{state_names[i]}.vel" for i in velocity_index(state_names)]


def with_velocity(states: NDArray, state_names: list[str] | tuple[str, ...], dt: float) -> NDArray:
    """(T, m) states of ONE episode, in time order -> (T, m + k): each with its velocities."""
    s = np.asarray(states, dtype=np.float64)
    idx = velocity_index(state_names)
    vel = np.zeros((len(s), len(idx)))
    vel[1:] = (s[1:, idx] - s[:-1, idx]) / dt
    return np.concatenate([s, vel], axis=1).astype(np.asarray(states).dtype)


class StateVelocity(gym.ObservationWrapper):
    """Appends the velocities of `with_velocity` to `agent_pos`, step by step."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        u = env.unwrapped
        self.names = list(u.agent_pos_names) + velocity_names(u.agent_pos_names)
        self._idx = velocity_index(u.agent_pos_names)
        self._dt = float(u.control_dt)
        self._last: NDArray | None = None
        spaces = dict(env.observation_space.spaces)
        box = spaces["agent_pos"]
        spaces["agent_pos"] = gym.spaces.Box(-np.inf, np.inf, (len(self.names),), box.dtype)
        self.observation_space = gym.spaces.Dict(spaces)

    @property
    def task_description(self) -> str:  # read by lerobot-eval through VectorEnv.call
        return self.env.unwrapped.task_description

    def reset(self, **kwargs):
        self._last = None
        return super().reset(**kwargs)

    def observation(self, obs: dict) -> dict:
        s = np.asarray(obs["agent_pos"])
        now = s[self._idx]
        vel = np.zeros(len(self._idx)) if self._last is None else (now - self._last) / self._dt
        self._last = now.copy()
        return {**obs, "agent_pos": np.concatenate([s, vel]).astype(s.dtype)}
