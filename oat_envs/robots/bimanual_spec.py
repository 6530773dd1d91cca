"""`BimanualSpec`: two (or more) single-arm robots mounted in one scene, each with a prefix.

Each arm is a `RobotSpec` (the single-arm description: joints, actuators, hand, grasp
profile, action block) mounted at a base pose in the world with a prefix (`arm0/`, `arm1/`):
every name of that arm in the scene model is the prefix + the `RobotSpec` name
(`arm0/shoulder_pan_joint`, `arm1/gripper/fingers_actuator`). `ArmMount` gives the prefixed
names; `BimanualSpec.build_spec()` the `MjSpec` of all arms (and their wrist cameras,
`arm0/wrist` ...), ready for `oat_envs.scene.configure_scene`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.action import ActionLayout
from oat_envs.robots.spec import RobotSpec


@dataclass(frozen=True)
class ArmMount:
    """One arm of a multi-arm set-up: its robot, its prefix and its base pose in the world.

    Attributes:
        name: the arm's name, "arm0" ...; the prefix of its names is `name + "/"`.
        robot: the single-arm description (names without the prefix).
        base_pos: (3,) the robot base in the world [m].
        base_yaw: rotation of the robot base about world z [rad] (0: reaching along +x).
    """

    name: str
    robot: RobotSpec
    base_pos: tuple[float, float, float]
    base_yaw: float = 0.0

    @property
    def prefix(self) -> str:
        return f"{self.name}/"

    def names(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(self.prefix + n for n in names)

    @property
    def ee_site(self) -> str:
        return self.prefix + self.robot.ee_site

    @property
    def arm_joint_names(self) -> tuple[str, ...]:
        return self.names(self.robot.arm_joint_names)

    @property
    def arm_actuator_names(self) -> tuple[str, ...]:
        return self.names(self.robot.arm_actuator_names)

    @property
    def hand_joint_names(self) -> tuple[str, ...]:
        return self.names(self.robot.hand_joint_names)

    @property
    def hand_actuator_names(self) -> tuple[str, ...]:
        return self.names(self.robot.hand_actuator_names)

    @property
    def base_quat(self) -> NDArray:
        """(w, x, y, z) of the base rotation."""
        return np.array([np.cos(self.base_yaw / 2), 0.0, 0.0, np.sin(self.base_yaw / 2)])

    def base_to_world(self, p: NDArray) -> NDArray:
        """A point (3,) in this arm's base frame -> the world frame."""
        c, s = np.cos(self.base_yaw), np.sin(self.base_yaw)
        r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return np.asarray(self.base_pos, dtype=float) + r @ np.asarray(p, dtype=float)


@dataclass(frozen=True)
class BimanualSpec:
    """Several arms in one scene (see the module docstring).

    Attributes:
        name: registry name, e.g. "bimanual_ur5e_2f85".
        arms: the mounted arms, in action order.
        description: one line for people.
        add_wrist_cameras: give every arm a wrist camera `<arm>/wrist`.
    """

    name: str
    arms: tuple[ArmMount, ...]
    description: str = ""
    add_wrist_cameras: bool = field(default=True)

    def __post_init__(self) -> None:
        names = [a.name for a in self.arms]
        if len(self.arms) < 2 or len(set(names)) != len(names):
            raise ValueError(f"a BimanualSpec needs >= 2 arms with distinct names, got {names}")

    @property
    def action_layout(self) -> ActionLayout:
        """The arms' blocks concatenated, named by the arms (`arm0/ee_pos` ...)."""
        return ActionLayout(
            tuple(a.robot.action_layout for a in self.arms), tuple(a.name for a in self.arms)
        )

    def build_spec(self) -> mujoco.MjSpec:
        """A fresh MjSpec: an empty world with every arm attached at its base (prefixed)."""
        from oat_envs.scene import add_wrist_camera  # scene imports robots.spec, not this

        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        first = self.arms[0].robot.build_spec()
        # Attaching keeps the parent's solver options: take the (identical) arms' options.
        spec.option.impratio = first.option.impratio
        spec.option.cone = first.option.cone
        spec.option.integrator = first.option.integrator
        for arm in self.arms:
            child = arm.robot.build_spec()
            if self.add_wrist_cameras:
                add_wrist_camera(child, arm.robot)
            frame = spec.worldbody.add_frame(pos=list(arm.base_pos), quat=list(arm.base_quat))
            spec.attach(child, frame=frame, prefix=arm.prefix)
        return spec

    @property
    def licence_files(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(f for a in self.arms for f in a.robot.licence_files))
