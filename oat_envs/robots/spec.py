"""`RobotSpec`: everything the envs, the retargeter and the recorder need to know about a robot.

A robot is an arm with a hand mounted at the arm's attachment site. Its spec yields:

- `build_spec()`: a fresh `mujoco.MjSpec` of the whole robot (arm + hand, actuators, `ee_site`),
  rooted at the robot base, ready to be attached into a scene;
- `action_layout`: this arm's `ArmActionLayout` (`oat_envs.action`; hand entries = hand
  actuators, ranges = their ctrlrange);
- `hand_model()`: the hand only, its world frame equal to the end-effector site frame, one
  joint per hand action entry (see README.md for the one exception, the 2F-85);
- `hand_q_from_ctrl` / `hand_ctrl_from_q`: the linear map between hand action and hand q.

End-effector frame (every robot): +z from the wrist towards the fingertips (approach), +x out of
the palm (grasping side), +y = z x x (for a parallel gripper, the closing line).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.action import ArmActionLayout

EndEffector = Literal["parallel_gripper", "five_finger", "four_finger", "three_finger"]
END_EFFECTORS: tuple[str, ...] = ("parallel_gripper", "five_finger", "four_finger", "three_finger")

KEYPOINTS: dict[str, tuple[str, ...]] = {
    "parallel_gripper": ("left_pad", "right_pad"),
    "three_finger": ("thumb_tip", "index_tip", "pinky_tip"),
    "four_finger": (
        "thumb_tip",
        "index_tip",
        "middle_tip",
        "ring_tip",
        "thumb_mid",
        "index_mid",
        "middle_mid",
        "ring_mid",
    ),
    "five_finger": (
        "thumb_tip",
        "index_tip",
        "middle_tip",
        "ring_tip",
        "little_tip",
        "thumb_mid",
        "index_mid",
        "middle_mid",
        "ring_mid",
        "little_mid",
    ),
}
"""Keypoint site names in `hand_model()`, per end-effector kind (fixed contract)."""


@dataclass(frozen=True)
class GraspProfile:
    """How the scripted experts use a hand (privileged, robot-specific constants).

    Attributes:
        open_ctrl: (n,) hand ctrl for an open hand.
        close_ctrl: (n,) hand ctrl for a firm grasp (may squeeze beyond contact).
        tcp_offset: (3,) grasp centre in the ee frame [m] (the point that should meet the
            object's grasp point).
        grasp_rotvec: (3,) rotation vector of the ee frame in the *grasp frame* (z down,
            y along the closing line, x = y cross z) [rad]; zero when the hand closes along its
            own y axis approaching straight down (the 2F-85, the Jaco).
        task_grasp_rotvec: per-task overrides of `grasp_rotvec`, as (task name, rotvec) pairs.
        task_close_ctrl: per-task overrides of `close_ctrl`, as (task name, ctrl) pairs (a
            fingertip pinch sized for the cubes does not reach the thinner knife handle).
        close_time: seconds to hold after commanding `close_ctrl` before lifting [s].
        release_ctrl: (n,) hand ctrl to let go of a placed object (defaults to open_ctrl);
            a small opening that does not sweep the fingers across the scene.
        min_tcp_height: the lowest grasp-centre height above the table the hand allows
            (its fingers stay clear of the table) [m]; objects are grasped at their centre
            height or this, whichever is higher.
    """

    open_ctrl: tuple[float, ...]
    close_ctrl: tuple[float, ...]
    tcp_offset: tuple[float, float, float]
    grasp_rotvec: tuple[float, float, float] = (0.0, 0.0, 0.0)
    task_grasp_rotvec: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    task_close_ctrl: tuple[tuple[str, tuple[float, ...]], ...] = ()
    close_time: float = 0.5
    release_ctrl: tuple[float, ...] | None = None
    min_tcp_height: float = 0.024

    def rotvec_for(self, task: str | None) -> tuple[float, float, float]:
        """`grasp_rotvec` for task `task` (its env name, e.g. "TakeKnife"): the task's
        override where there is one."""
        return dict(self.task_grasp_rotvec).get(task, self.grasp_rotvec)


@dataclass(frozen=True)
class RobotSpec:
    """A robot: arm + hand. Names refer to the compiled robot model (and so to the env model).

    Attributes:
        name: registry name, e.g. "ur5e_2f85".
        end_effector: "parallel_gripper" | "five_finger" | "three_finger".
        action_layout: the action's names and slices; hand entries are the hand actuators.
        ee_site: name of the end-effector site (frame convention in the module docstring).
        arm_joint_names: arm joints, base to wrist (their q is agent_pos' first block).
        arm_actuator_names: position actuators of the arm joints, same order.
        hand_joint_names: hand joints whose q is agent_pos' second block; one per hand_model
            joint, same order and same value (rad).
        hand_actuator_names: hand actuators, the action's hand entries, same order.
        home_arm_q: (n_arm,) home arm joint angles [rad].
        hand_q_matrix, hand_q_offset: hand q = hand_q_matrix @ ctrl + hand_q_offset,
            shapes (n_hand_q, n_ctrl) and (n_hand_q,).
        keypoint_sites: keypoint site names in hand_model() (and, prefixed, in the robot).
        grasp: constants for the scripted experts.
        licence_files: licence files of the models used (paths in the installed packages).
        build_spec: returns a fresh MjSpec of the robot (arm + hand).
        build_hand_spec: returns a fresh MjSpec of the hand-only kinematic model.
        robot_contact_geom_prefixes: geom-name prefixes of the robot (for contact queries).
    """

    name: str
    end_effector: EndEffector
    action_layout: ArmActionLayout
    ee_site: str
    arm_joint_names: tuple[str, ...]
    arm_actuator_names: tuple[str, ...]
    hand_joint_names: tuple[str, ...]
    hand_actuator_names: tuple[str, ...]
    home_arm_q: tuple[float, ...]
    hand_q_matrix: tuple[tuple[float, ...], ...]
    hand_q_offset: tuple[float, ...]
    keypoint_sites: tuple[str, ...]
    grasp: GraspProfile
    licence_files: tuple[str, ...]
    build_spec: Callable[[], mujoco.MjSpec] = field(repr=False)
    build_hand_spec: Callable[[], mujoco.MjSpec] = field(repr=False)
    arm_joint_velocity_limits: tuple[float, ...] = ()
    description: str = ""
    wrist_camera: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (-0.10, 0.0, 0.0),
        (0.0, 0.0, 0.20),
    )
    """(eye, target) of the wrist camera in the ee frame [m]."""
    ik_fingers_above_table: bool = False
    """Whether the IK keeps the fingers (at the open pose) above the table too, not only the
    arm and the hand base: long fingers reaching below the palm (the Allegro, the LEAP)."""
    physics_substeps: int = 16
    """MuJoCo steps per 30 Hz control step (timestep 1 / (30 * this)). 16 (1/480 s) for every
    robot today. Fewer were tried for the 2F-85 and rejected (benchmarks/README.md, env step):
    12 (1/360 s) kept its experts at 150/150 but lowered the synthetic operator's Stack (93 vs
    103 of 160, paired by seed p 0.04); 8 (1/240 s) lowered it more (53 vs 68 of 100) and lost
    the Shadow's and the Allegro's grasps. The two-arm env always uses 16."""

    def __post_init__(self) -> None:
        if self.physics_substeps < 1:
            raise ValueError(f"physics_substeps must be >= 1, got {self.physics_substeps}")
        if self.end_effector not in END_EFFECTORS:
            raise ValueError(
                f"end_effector must be one of {END_EFFECTORS}, got {self.end_effector!r}"
            )
        n_arm = len(self.arm_joint_names)
        if len(self.arm_actuator_names) != n_arm or len(self.home_arm_q) != n_arm:
            raise ValueError("arm_joint_names, arm_actuator_names and home_arm_q must match")
        if tuple(self.action_layout.hand_names) != tuple(self.hand_actuator_names):
            raise ValueError("action_layout.hand_names must equal hand_actuator_names")
        a = np.asarray(self.hand_q_matrix, dtype=float)
        if a.shape != (len(self.hand_joint_names), len(self.hand_actuator_names)):
            raise ValueError(
                f"hand_q_matrix must be (n_hand_joints, n_hand_actuators) = "
                f"({len(self.hand_joint_names)}, {len(self.hand_actuator_names)}), got {a.shape}"
            )
        if len(self.hand_q_offset) != len(self.hand_joint_names):
            raise ValueError("hand_q_offset must have one entry per hand joint")
        missing = set(KEYPOINTS[self.end_effector][:2]) - set(self.keypoint_sites)
        if missing:
            raise ValueError(f"keypoint_sites lacks the required {sorted(missing)}")

    # ------------------------------------------------------------------ models

    def robot_model(self) -> mujoco.MjModel:
        """The compiled robot alone (arm + hand), base at the world origin."""
        return self.build_spec().compile()

    def hand_model(self) -> mujoco.MjModel:
        """The hand only: world frame = the ee site frame, joints in `hand_joint_names` order.

        Sites: `keypoint_sites`. Use with `mujoco.mj_kinematics` (FK only; no actuators).
        """
        return self.build_hand_spec().compile()

    # ------------------------------------------------------------------ hand maps

    @property
    def n_hand_q(self) -> int:
        return len(self.hand_joint_names)

    def hand_q_from_ctrl(self, ctrl: NDArray) -> NDArray:
        """(n_ctrl,) hand actuator ctrl -> (n_hand_q,) hand joint angles [rad] (linear)."""
        c = np.asarray(ctrl, dtype=float).reshape(-1)
        if c.shape[0] != len(self.hand_actuator_names):
            raise ValueError(
                f"hand ctrl has {c.shape[0]} entries, {self.name} has "
                f"{len(self.hand_actuator_names)}: {list(self.hand_actuator_names)}"
            )
        return np.asarray(self.hand_q_matrix) @ c + np.asarray(self.hand_q_offset)

    def hand_ctrl_from_q(self, q: NDArray) -> NDArray:
        """(n_hand_q,) hand joint angles [rad] -> (n_ctrl,) ctrl (least squares, clipped)."""
        qq = np.asarray(q, dtype=float).reshape(-1)
        if qq.shape[0] != self.n_hand_q:
            raise ValueError(
                f"hand q has {qq.shape[0]} entries, {self.name} has {self.n_hand_q}: "
                f"{list(self.hand_joint_names)}"
            )
        pinv, offset, lo, hi = self._ctrl_map()
        return np.minimum(np.maximum(pinv @ (qq - offset), lo), hi)  # np.clip costs ~10 us

    def _ctrl_map(self) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """(pinv of hand_q_matrix, q offset, ctrl low, ctrl high), computed once: the map is
        called every retargeting frame."""
        cached = self.__dict__.get("_ctrl_map_cache")
        if cached is None:
            cached = (
                np.linalg.pinv(np.asarray(self.hand_q_matrix, dtype=float)),
                np.asarray(self.hand_q_offset, dtype=float),
                np.asarray(self.action_layout.hand_low, dtype=float),
                np.asarray(self.action_layout.hand_high, dtype=float),
            )
            object.__setattr__(self, "_ctrl_map_cache", cached)
        return cached


class RobotRegistry(Mapping[str, RobotSpec]):
    """Read-only name -> RobotSpec mapping; unknown names raise a KeyError listing valid ones."""

    def __init__(self, factories: Mapping[str, Callable[[], RobotSpec]]) -> None:
        self._factories = dict(factories)
        self._cache: dict[str, RobotSpec] = {}

    def __getitem__(self, name: str) -> RobotSpec:
        if name not in self._factories:
            raise KeyError(f"unknown robot {name!r}; valid robots: {sorted(self._factories)}")
        if name not in self._cache:
            self._cache[name] = self._factories[name]()
        return self._cache[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._factories)

    def __len__(self) -> int:
        return len(self._factories)

    def get_spec(self, name: str) -> RobotSpec:
        """Like `self[name]` but raises ValueError (for keyword-argument validation)."""
        if name not in self._factories:
            raise ValueError(f"unknown robot {name!r}; valid robots: {sorted(self._factories)}")
        return self[name]


def add_position_actuator(
    spec: mujoco.MjSpec,
    name: str,
    joint: str,
    kp: float,
    kv: float,
    ctrlrange: tuple[float, float],
    forcerange: tuple[float, float] | None = None,
) -> None:
    """Add a position servo (gain kp [N m/rad], damping kv [N m s/rad]) on `joint`."""
    act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    act.gainprm[0] = kp
    act.biasprm[0] = 0.0
    act.biasprm[1] = -kp
    act.biasprm[2] = -kv
    act.ctrllimited = 1
    act.ctrlrange = np.asarray(ctrlrange, dtype=float)
    if forcerange is not None:
        act.forcelimited = 1
        act.forcerange = np.asarray(forcerange, dtype=float)


def enable_gravcomp(body: mujoco.MjsBody) -> None:
    """Gravity compensation for `body` and its subtree (the real arms compensate internally)."""
    body.gravcomp = 1.0
    for child in body.bodies:
        enable_gravcomp(child)
