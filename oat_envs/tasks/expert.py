"""The scripted-expert base: privileged-state state machines that solve a task for every robot.

Each task's expert lives beside its task (`oat_envs/tasks/<task>.py`) and fills in `plan()`.

The expert plans a list of phases (tcp target, hand yaw, hand ctrl, dwell) from the object poses
and moves its *commanded* wrist pose towards each target at a bounded speed (<= MAX_SPEED m/s,
<= MAX_ANGULAR_SPEED rad/s) and the hand ctrl at a bounded rate, so that the command is smooth
enough for a human hand to imitate (it drives the synthetic operator). It reads only what
`ExpertScene` declares of `env.unwrapped`: object poses, ee pose, robot spec, layout, IK.

Grasp frame at yaw psi: z = -z_world (down), y (closing line) = (cos psi, sin psi, 0),
x = y cross z. The ee frame is the grasp frame rotated by the robot's `grasp.grasp_rotvec`
(identity for the 2F-85 and the Jaco; the Shadow hand pinches with its palm turned down).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import mink
import numpy as np
from numpy.typing import NDArray

from oat_envs.action import ActionLayout
from oat_envs.robots.spec import RobotSpec
from oat_envs.tasks.base import Scene, Task, quat_yaw

MAX_SPEED = 0.25  # m/s, commanded wrist translation
MAX_ANGULAR_SPEED = 1.2  # rad/s, commanded wrist rotation
HAND_RATE = 1.5  # hand ranges per second (full open->close in ~0.67 s)
ARRIVE_TOL = 0.01  # m, actual tcp within this of the target to finish a phase
MAX_RETRIES = 2  # new attempts after a missed or lost grasp
HELD_DIST = 0.08  # m, carrying: the object's centre farther than this from the tcp = not held


class ArmKinematics(Protocol):
    """The arm's IK as the expert uses it (`oat_envs.ik.ArmIK`)."""

    def fk(self, arm_q: NDArray) -> tuple[NDArray, NDArray]:
        """(ee position (3,) [m], ee rotation (3, 3)) at arm joint angles `arm_q`."""

    def reachability(self, position: NDArray, rotation: NDArray, dt: float) -> float:
        """A cost of reaching the ee pose (lower = reached better)."""


class ExpertScene(Scene, Protocol):
    """What an expert reads of the env (`OatEnv` implements it): the task's scene plus the
    robot, the action layout, the control period [s], the task and the arm's kinematics."""

    robot: RobotSpec
    layout: ActionLayout
    control_dt: float
    task: Task
    ik: ArmKinematics

    def ee_pose(self) -> tuple[NDArray, NDArray]:
        """Current ee (position (3,) [m], rotation (3, 3)) in the robot base frame."""


def topdown_rotation(yaw: float, tilt: float = 0.0) -> NDArray:
    """(3, 3) ee rotation: approach down, ee y at `yaw`; `tilt` turns the palm (+x) downwards.

    With tilt b the world's down direction is (sin b, 0, cos b) in the ee frame.
    """
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    x = np.cross(y, z)
    r = np.stack([x, y, z], axis=1)
    if tilt:
        c, s = np.cos(tilt), np.sin(tilt)
        r = r @ np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return r


def closest_yaw(angle: float, reference: float, period: float) -> float:
    """`angle + k * period` closest to `reference` [rad]."""
    return float(reference + (angle - reference + period / 2) % period - period / 2)


def move_command(
    command: tuple[NDArray, NDArray, NDArray],
    goal: tuple[NDArray, NDArray, NDArray],
    dt: float,
    hand_step: NDArray,
) -> tuple[NDArray, NDArray, NDArray, bool]:
    """One control step of a commanded (ee position, ee rotation, hand ctrl) towards `goal`
    at bounded speed (MAX_SPEED, MAX_ANGULAR_SPEED, `hand_step` per step); the new command
    and whether it now equals the goal."""
    cmd_pos, cmd_rot, cmd_hand = command
    pos_goal, rot_goal, hand_goal = goal
    delta = pos_goal - cmd_pos
    dist = float(np.linalg.norm(delta))
    step = MAX_SPEED * dt
    new_pos = pos_goal.copy() if dist <= step else cmd_pos + delta * (step / dist)
    r_err = mink.SO3.from_matrix(cmd_rot.T @ rot_goal).log()
    ang = float(np.linalg.norm(r_err))
    ang_step = MAX_ANGULAR_SPEED * dt
    frac = 1.0 if ang <= ang_step else ang_step / ang
    new_rot = cmd_rot @ mink.SO3.exp(r_err * frac).as_matrix()
    new_hand = cmd_hand + np.clip(hand_goal - cmd_hand, -hand_step, hand_step)
    at_goal = dist <= step and frac == 1.0 and bool(np.allclose(new_hand, hand_goal))
    return new_pos, new_rot, new_hand, at_goal


@dataclass
class Phase:
    """Move the tcp to `tcp` (3,) at hand yaw `yaw`, hand ctrl `hand`, then dwell `dwell` s."""

    name: str
    tcp: NDArray | Callable[[], NDArray]
    yaw: float
    hand: NDArray
    dwell: float = 0.0
    tol: float = ARRIVE_TOL
    on_enter: Callable[[], None] | None = None
    timeout: float = np.inf  # s; move on once the phase has lasted this long (blocked motion)


class PhasedExpert:
    """The phase bookkeeping every scripted expert shares: the plan, the current phase, its
    timers and the plan's memo (one arm: `ScriptedExpert`; several: `BimanualExpert`)."""

    phases: list

    def reset_plan(self) -> None:
        self.phases = []
        self.index = 0
        self.timer = 0.0
        self.elapsed = 0.0
        self.memo: dict[str, Any] = {}

    @property
    def done(self) -> bool:
        return bool(self.phases) and self.index >= len(self.phases)

    @property
    def phase_name(self) -> str:
        return self.phases[self.index].name if self.index < len(self.phases) else "done"

    @property
    def retries(self) -> int:
        return int(self.memo.get("retries", 0))

    def plan(self) -> list:
        raise NotImplementedError

    def retry(self) -> None:
        """Plan again from the current state (the hand opens on the way back to the object),
        counting the attempt: what a person does after a missed or dropped grasp."""
        self.memo = {"retries": self.retries + 1}
        self.phases = self.plan()
        self.index = 0
        self.timer = self.elapsed = 0.0

    def tick(self, arrived: bool, dwell: float, timeout: float) -> None:
        """One control step of the current phase: once arrived, dwell `dwell` s and move on
        (or move on after `timeout` s in the phase, a blocked motion)."""
        self.elapsed += self.dt
        if arrived or self.timer > 0.0:
            self.timer += self.dt
        if (self.timer >= dwell + self.dt - 1e-9 and arrived) or self.elapsed > timeout:
            self.index += 1
            self.timer = 0.0
            self.elapsed = 0.0


class ScriptedExpert(PhasedExpert):
    """Callable obs -> action; `reset()` before each episode (done lazily on a new episode)."""

    def __init__(self, env: gym.Env) -> None:
        self.env: ExpertScene = env.unwrapped
        self.robot = self.env.robot
        self.layout = self.env.layout
        self.dt = self.env.control_dt
        g = self.robot.grasp
        self.open = np.asarray(g.open_ctrl, dtype=float)
        close = dict(g.task_close_ctrl).get(self.env.task.name, g.close_ctrl)
        self.close = np.asarray(close, dtype=float)
        self.release = np.asarray(
            g.release_ctrl if g.release_ctrl is not None else g.open_ctrl, dtype=float
        )
        rotvec = g.rotvec_for(self.env.task.name)
        self.r_grasp_ee = mink.SO3.exp(np.asarray(rotvec, dtype=float)).as_matrix()
        self.tcp_offset = np.asarray(g.tcp_offset, dtype=float)
        span = np.asarray(self.layout.hand_high) - np.asarray(self.layout.hand_low)
        self.hand_step = HAND_RATE * span * self.dt
        _, r_home = self.env.ik.fk(np.asarray(self.robot.home_arm_q))
        g_home = r_home @ self.r_grasp_ee.T  # the grasp frame at home
        self.home_yaw = float(np.arctan2(g_home[1, 1], g_home[0, 1]))
        self.phases: list[Phase] = []
        self.reset()

    # ------------------------------------------------------------------ public

    def reset(self) -> None:
        """Forget the plan; the next call plans from the current state."""
        self.reset_plan()
        self.cmd_pos: NDArray | None = None
        self.cmd_rot: NDArray | None = None
        self.cmd_hand = self.open.copy()

    def __call__(self, obs: Any = None) -> NDArray:
        if self.cmd_pos is None:
            pos, rot = self.env.ee_pose()
            self.cmd_pos, self.cmd_rot = pos, rot
            self.phases = self.plan()
        if self.index < len(self.phases):
            self._advance(self.phases[self.index])
            self._check_held()
        return self.layout.pack(self.cmd_pos, self.cmd_rot, self.cmd_hand).astype(np.float32)

    def _check_held(self) -> None:
        """While carrying, the object must move with the hand; if it never came up or fell
        out, try again (at most MAX_RETRIES times) instead of carrying nothing to the goal --
        the place targets are relative to where the object sits in the hand."""
        if self.phase_name not in ("carry", "lower") or self.retries >= MAX_RETRIES:
            return
        p, _ = self.env.object_pose(self.memo["object"])
        if np.linalg.norm(p - self.env.tcp_position()) > HELD_DIST:
            self.retry()

    # ------------------------------------------------------------------ task plans

    def plan(self) -> list[Phase]:
        raise NotImplementedError

    # ------------------------------------------------------------------ helpers

    def grasp_yaw(self, object_yaw: float, period: float) -> float:
        return closest_yaw(object_yaw, self.home_yaw, period)

    def tcp_to_ee(self, tcp: NDArray, rot: NDArray) -> NDArray:
        return tcp - rot @ self.tcp_offset

    def _advance(self, ph: Phase) -> None:
        if self.timer == 0.0 and ph.on_enter is not None and not self.memo.get(ph.name):
            ph.on_enter()
            self.memo[ph.name] = True
        tcp = ph.tcp() if callable(ph.tcp) else ph.tcp
        rot_goal = topdown_rotation(ph.yaw) @ self.r_grasp_ee
        pos_goal = self.tcp_to_ee(np.asarray(tcp, dtype=float), rot_goal)
        self.cmd_pos, self.cmd_rot, self.cmd_hand, at_goal = move_command(
            (self.cmd_pos, self.cmd_rot, self.cmd_hand),
            (pos_goal, rot_goal, ph.hand),
            self.dt,
            self.hand_step,
        )
        arrived = at_goal and np.linalg.norm(self.env.tcp_position() - tcp) <= ph.tol
        self.tick(bool(arrived), ph.dwell, ph.timeout)

    def pick_phases(
        self, obj: str, grasp_z: float, yaw_period: float, lift: float, yaw_offset: float = 0.0
    ) -> tuple[list[Phase], float]:
        """Approach above `obj`, descend to tcp height `grasp_z` (raised to the hand's
        `min_tcp_height`), close, lift by `lift` m."""
        pos, quat = self.env.object_pose(obj)
        grasp_z = max(grasp_z, self.robot.grasp.min_tcp_height)
        yaw = self.grasp_yaw(quat_yaw(quat) + yaw_offset, yaw_period)
        above = np.array([pos[0], pos[1], grasp_z + 0.12])
        at = np.array([pos[0], pos[1], grasp_z])
        up = np.array([pos[0], pos[1], grasp_z + lift])

        self.memo["object"] = obj

        g = self.robot.grasp
        return [
            Phase("above", above, yaw, self.open),
            Phase("descend", at, yaw, self.open, tol=0.008, timeout=3.0),
            Phase("close", at, yaw, self.close, dwell=g.close_time, tol=0.05),
            Phase("lift", up, yaw, self.close, tol=0.03),
        ], yaw

    def place_phases(self, goal_obj_pos: NDArray, yaw: float, release_dz: float) -> list[Phase]:
        """Carry the grasped object above `goal_obj_pos`, lower it, open, retreat."""

        def remember_offset() -> None:
            # Where the object sits relative to the tcp once grasped (it may slip a little).
            p, _ = self.env.object_pose(self.memo["object"])
            self.memo["grasp_offset"] = p - self.env.tcp_position()

        def tcp_for(dz: float) -> Callable[[], NDArray]:
            def f() -> NDArray:
                off = self.memo.get("grasp_offset", np.zeros(3))
                return goal_obj_pos + np.array([0.0, 0.0, dz]) - off

            return f

        return [
            Phase("carry", tcp_for(0.12), yaw, self.close, tol=0.03, on_enter=remember_offset),
            Phase(
                "lower",
                tcp_for(release_dz),
                yaw,
                self.close,
                tol=0.015,
                dwell=0.2,
                on_enter=remember_offset,
            ),
            Phase("release", tcp_for(release_dz), yaw, self.release, dwell=0.4, tol=0.05),
            Phase("retreat", tcp_for(0.15), yaw, self.release, tol=0.05),
        ]
