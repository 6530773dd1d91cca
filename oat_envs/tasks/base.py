"""Task base: objects, placement sampling, success predicate and named dense reward terms.

A task is composed with a robot and a scene (robosuite-style): it adds its objects to the scene
spec, places them from the seed, evaluates success, and names its dense reward terms. The env
sums them: reward = float(is_success) + sum(terms.values()).

A task sees the running simulation only through `Scene`, the small protocol below (the env
implements it); it never imports the env, so the env can import the tasks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray


class Scene(Protocol):
    """What a task may read and write of the simulated scene (`OatEnv` implements it)."""

    model: mujoco.MjModel
    data: mujoco.MjData

    def set_object_pose(self, name: str, pos: NDArray, quat: NDArray) -> None:
        """Place free object `name` at pos (3,) [m], quat (4,) (w x y z); zero its velocity."""

    def object_pose(self, name: str) -> tuple[NDArray, NDArray]:
        """(position (3,) [m], quaternion (4,) w x y z) of object `name`."""

    def object_velocity(self, name: str) -> NDArray:
        """Linear velocity (3,) [m/s] of object `name`."""

    def tcp_position(self) -> NDArray:
        """The hand's grasp centre (3,) [m]."""

    def contacts(self, geoms_a: set[int], geoms_b: set[int]) -> bool:
        """Whether any active contact joins a geom of `geoms_a` and one of `geoms_b`."""

    def hand_touches(self, obj: str) -> bool:
        """Whether the hand touches object `obj`."""

    def geom_ids(self, *names: str) -> set[int]:
        """The ids of the named geoms."""

    @property
    def hand_geoms(self) -> set[int]:
        """The geoms of the hand."""


@dataclass(frozen=True)
class PlacementSampler:
    """Uniform placement of object centres in an xy box with a yaw range, by rejection.

    Attributes:
        x_range, y_range: [m] in the world (= robot base) frame.
        yaw_range: [rad].
    """

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    yaw_range: tuple[float, float] = (0.0, 0.0)

    def sample(
        self,
        rng: np.random.Generator,
        avoid: list[NDArray] | None = None,
        min_distance: float = 0.0,
        tries: int = 200,
    ) -> tuple[NDArray, float]:
        """(xy (2,), yaw) at least `min_distance` from every point in `avoid`."""
        avoid = avoid or []
        for _ in range(tries):
            xy = np.array([rng.uniform(*self.x_range), rng.uniform(*self.y_range)])
            if all(np.linalg.norm(xy - a[:2]) >= min_distance for a in avoid):
                return xy, float(rng.uniform(*self.yaw_range))
        raise RuntimeError(
            f"placement sampler found no spot {min_distance} m clear of {len(avoid)} objects "
            f"in x {self.x_range}, y {self.y_range}; widen the ranges"
        )


def yaw_quat(yaw: float) -> NDArray:
    """(w, x, y, z) quaternion of a rotation by `yaw` [rad] about world z."""
    return np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])


def quat_yaw(quat: NDArray) -> float:
    """Yaw [rad] of the body x axis projected on the table, from a (w, x, y, z) quaternion."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return float(np.arctan2(mat[3], mat[0]))


def add_free_box(
    world: mujoco.MjsBody,
    name: str,
    half: tuple[float, float, float],
    rgba: tuple[float, float, float, float],
    mass: float,
) -> mujoco.MjsBody:
    """A free-floating box body `name` with one geom `name` (its centre is the body origin)."""
    body = world.add_body(name=name, pos=[0.5, 0.0, half[2]])
    body.add_freejoint(name=f"{name}_joint")
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half),
        rgba=list(rgba),
        mass=mass,
        friction=[1.2, 0.005, 0.0001],
        condim=4,
    )
    return body


class Task:
    """One manipulation task (subclasses fill in the hooks)."""

    name: str = ""
    description: str = ""
    horizon_s: float = 20.0
    n_arms: int = 1  # 2: a two-arm task (`oat_envs.bimanual_env.BimanualEnv`)
    object_names: tuple[str, ...] = ()
    reward_term_names: tuple[str, ...] = ()

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        """Add the task's bodies to the scene spec."""
        raise NotImplementedError

    def place(self, scene: Scene, rng: np.random.Generator) -> None:
        """Write the initial object poses into scene.data (qpos / mocap_pos)."""
        raise NotImplementedError

    def evaluate(self, scene: Scene) -> tuple[bool, dict[str, float]]:
        """(is_success, {term name: value}) for the current state; called once per step."""
        raise NotImplementedError

    def reset_counters(self) -> None:
        """Clear hold-time counters (called on env reset)."""

    # Extra environment_state entries (e.g. a target position); names and values.
    def extra_state_names(self) -> list[str]:
        return []

    def extra_state(self, scene: Scene) -> NDArray:
        return np.zeros(0)
