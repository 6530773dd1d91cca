"""What a state-based policy sees as `observation.state`: ONE definition of the layout, used
by the env at evaluation (`gym_oat/<Task>-v0`, `PolicyState`) and by the training copy of a
dataset (`benchmarks.il.prepare.training_copy`, `policy_state`), so the two agree exactly.

From the recorded `agent_pos` (arm q, hand q, ee pose; names in `agent_pos_names`):

- `hand_state=False` leaves out the hand's own joints (`<hand joint>.pos` of the robot's
  `hand_joint_names`). Why: in the demos the hand's state is a lagged copy of the hand command
  the policy must output, so a policy that sees it copies it, and any early error feeds back
  (a small close command moves the gripper, the moved gripper "says" close harder: the
  copycat loop measured with `benchmarks.il.closedloop_check`, benchmarks/README.md). Without
  it, the close has to come from where the arm is relative to the objects
  (`environment_state` holds their poses).
- `velocity=True` appends the finite-difference velocities of the kept elements

      v_t = (s_t - s_{t-1}) / control_dt   (v_0 = 0 at reset)

  for every kept state element except the ee quaternion (whose finite differences say nothing
  a joint velocity does not), named `<name>.vel`.
- `object_relative=True` appends, after those, every object's position in `environment_state`
  (each `<obj>.x/.y/.z` triple) minus the ee position, named `<obj>-ee.x` ... Why: a policy
  normalises each input by its spread over the demos (the cubes' and the ee's positions spread
  over ~10 cm), so the few millimetres between the hand and the cube that decide a grasp are a
  small difference of two large normalised inputs; the offset gives them directly, at the scale
  of the reach. One-arm robots (one `ee.x/.y/.z`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

QUATERNION_SUFFIXES = (".qw", ".qx", ".qy", ".qz")
EE_POSITION_NAMES = ("ee.x", "ee.y", "ee.z")  # in the env's agent_pos / observation.state


def ee_position_index(
    state_names: list[str] | tuple[str, ...], arms: tuple[str, ...] = ()
) -> list[int]:
    """Indices of ee.x, ee.y, ee.z in the state vector named `state_names`; with several
    `arms` (their state names prefixed, `arm0.ee.x`), of each arm's, in the arms' order."""
    names = list(state_names)
    want = [f"{a}.{n}" for a in arms for n in EE_POSITION_NAMES] if arms else EE_POSITION_NAMES
    missing = [n for n in want if n not in names]
    if missing:
        raise ValueError(f"state has no {missing}; names: {names}")
    return [names.index(n) for n in want]


def hand_state_names(robot: str) -> list[str]:
    """The `agent_pos` names of the hand joints of the one-arm robot `robot`."""
    from oat_envs.robots import ROBOTS

    if robot not in ROBOTS:
        raise ValueError(
            f"hand_state=False knows the hand joints of one-arm robots only "
            f"({sorted(ROBOTS)}), not {robot!r}"
        )
    return [f"{j}.pos" for j in ROBOTS[robot].hand_joint_names]


def object_position_names(env_names) -> list[str]:
    """The objects of `environment_state` with a position: each `<obj>` of a consecutive
    `<obj>.x`, `<obj>.y`, `<obj>.z`, in order."""
    names = list(env_names)
    return [
        n[:-2]
        for i, n in enumerate(names[:-2])
        if n.endswith(".x") and names[i + 1 : i + 3] == [n[:-2] + ".y", n[:-2] + ".z"]
    ]


def object_offset_names(env_names) -> list[str]:
    """The names of the appended object-minus-ee offsets, in order."""
    return [f"{o}-ee.{c}" for o in object_position_names(env_names) for c in "xyz"]


def object_offset_index(state_names, env_names) -> tuple[list[int], list[int]]:
    """Where `object_offsets` reads: the ee position's columns in the state named
    `state_names` (one arm) and each object's position columns in the environment state named
    `env_names`, in `object_offset_names` order. Raises ValueError naming what is missing."""
    objects = object_position_names(env_names)
    if not objects:
        raise ValueError(f"environment_state has no object positions; names: {list(env_names)}")
    names = list(env_names)
    return ee_position_index(state_names), [names.index(f"{o}.{c}") for o in objects for c in "xyz"]


def object_offsets(states: NDArray, env_states: NDArray, index) -> NDArray:
    """(..., m) states and (..., e) environment states -> (..., 3 k): each object's position
    minus the ee position, at the columns `index` (`object_offset_index`) names."""
    ee_cols, obj_cols = index
    ee = np.asarray(states)[..., ee_cols]
    obj = np.asarray(env_states)[..., obj_cols].reshape(*ee.shape[:-1], -1, 3)
    return (obj - ee[..., None, :]).reshape(*ee.shape[:-1], -1)


def kept_index(state_names, hand: list[str] | None = None) -> list[int]:
    """Indices of the recorded state elements the policy sees: all but the names in `hand`."""
    drop = set(hand or ())
    missing = drop - set(state_names)
    if missing:
        raise ValueError(f"state has no {sorted(missing)}; names: {list(state_names)}")
    return [i for i, n in enumerate(state_names) if n not in drop]


def velocity_index(state_names: list[str] | tuple[str, ...]) -> list[int]:
    """Indices of the state elements that get a velocity (all but the quaternions')."""
    return [i for i, n in enumerate(state_names) if not n.endswith(QUATERNION_SUFFIXES)]


def velocity_names(state_names: list[str] | tuple[str, ...]) -> list[str]:
    """The names of the appended velocities, in order."""
    return [f"{state_names[i]}.vel" for i in velocity_index(state_names)]


def policy_state_names(
    state_names,
    hand: list[str] | None = None,
    velocity: bool = False,
    env_names=None,
):
    """The names of the policy's state elements, in order (with the object offsets when
    `env_names`, the environment_state's names, are given)."""
    kept = [state_names[i] for i in kept_index(state_names, hand)]
    offsets = object_offset_names(env_names) if env_names is not None else []
    return kept + (velocity_names(kept) if velocity else []) + offsets


def with_velocity(states: NDArray, state_names: list[str] | tuple[str, ...], dt: float) -> NDArray:
    """(T, m) states of ONE episode, in time order -> (T, m + k): each with its velocities."""
    s = np.asarray(states, dtype=np.float64)
    idx = velocity_index(state_names)
    vel = np.zeros((len(s), len(idx)))
    vel[1:] = (s[1:, idx] - s[:-1, idx]) / dt
    return np.concatenate([s, vel], axis=1).astype(np.asarray(states).dtype)


def policy_state(
    states: NDArray,
    state_names,
    dt: float,
    hand: list[str] | None = None,
    velocity: bool = False,
    env_states: NDArray | None = None,
    env_names=None,
) -> NDArray:
    """(T, m) recorded states of ONE episode, in time order -> (T, k) the policy's states
    (with the object offsets when `env_states` and their `env_names` are given)."""
    keep = kept_index(state_names, hand)
    s = np.asarray(states)[:, keep]
    s = with_velocity(s, [state_names[i] for i in keep], dt) if velocity else s
    if env_states is None:
        return s
    offsets = object_offsets(states, env_states, object_offset_index(state_names, env_names))
    return np.concatenate([s, offsets], axis=1).astype(s.dtype)


class PolicyState(gym.ObservationWrapper):
    """`agent_pos` as `policy_state` makes it, step by step (without the hand's joints when
    `hand_state` is False, with velocities when `velocity`, with the object offsets when
    `object_relative`)."""

    def __init__(
        self,
        env: gym.Env,
        hand_state: bool = True,
        velocity: bool = False,
        object_relative: bool = False,
    ) -> None:
        super().__init__(env)
        u = env.unwrapped
        names = list(u.agent_pos_names)
        robot = u.bimanual.name if hasattr(u, "bimanual") else u.robot.name
        hand = None if hand_state else hand_state_names(robot)
        self._keep = kept_index(names, hand)
        kept = [names[i] for i in self._keep]
        env_names = list(u.environment_state_names) if object_relative else None
        # read once here: the columns each step's offsets come from (or a clear error)
        self._offsets = object_offset_index(names, env_names) if object_relative else None
        self.names = policy_state_names(names, hand, velocity, env_names)
        self._idx = velocity_index(kept) if velocity else []
        self._velocity = velocity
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
        raw = np.asarray(obs["agent_pos"])
        s = raw[self._keep]
        parts = [s]
        if self._velocity:
            now = s[self._idx]
            vel = np.zeros(len(self._idx)) if self._last is None else (now - self._last) / self._dt
            self._last = now.copy()
            parts.append(vel)
        if self._offsets is not None:
            parts.append(object_offsets(raw, obs["environment_state"], self._offsets))
        return {**obs, "agent_pos": np.concatenate(parts).astype(s.dtype)}
