"""What two-arm tasks and their experts see of the env, and the two-arm scripted-expert base.

`BimanualScene` extends the task's `Scene` with per-arm access (`tcp_position(arm)`,
`hand_touches(obj, arm)`); `oat_envs.bimanual_env.BimanualEnv` implements it. A two-arm
expert plans `DualPhase`s: each gives every arm a goal (tcp, yaw, hand ctrl) or lets it hold
its command, and ends when every arm with a goal has arrived (and the dwell has passed), so
the arms move together where the task needs it (LiftBox) and in turn where it does not
(Handover). Each arm's command moves at the single-arm expert's bounded speeds
(`expert.move_command`), so a person can imitate it with two hands.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import mink
import numpy as np
from numpy.typing import NDArray

from oat_envs.action import ActionLayout
from oat_envs.tasks.base import Scene, Task
from oat_envs.tasks.expert import (
    ARRIVE_TOL,
    HAND_RATE,
    HELD_DIST,
    MAX_RETRIES,
    PhasedExpert,
    closest_yaw,
    move_command,
    topdown_rotation,
)


class BimanualScene(Scene, Protocol):
    """The task's view of a multi-arm scene (arm = 0, 1, ...)."""

    def tcp_position(self, arm: int = 0) -> NDArray:
        """Arm `arm`'s grasp centre (3,) [m]."""

    def hand_touches(self, obj: str, arm: int | None = None) -> bool:
        """Whether hand `arm` (any when None) touches object `obj`."""


class MultiArmKinematics(Protocol):
    """`oat_envs.ik_multi.MultiArmIK` as the expert uses it."""

    def fk(self, arm_qs: Sequence[NDArray]) -> list[tuple[NDArray, NDArray]]:
        """Each arm's ee (position (3,), rotation (3, 3)) at the given configurations."""


class BimanualExpertScene(BimanualScene, Protocol):
    """What a two-arm expert reads of the env (`BimanualEnv`)."""

    arms: tuple[Any, ...]  # oat_envs.robots.ArmMount
    layout: ActionLayout
    control_dt: float
    task: Task
    ik: MultiArmKinematics

    def ee_pose(self, arm: int = 0) -> tuple[NDArray, NDArray]:
        """Arm `arm`'s ee (position (3,) [m], rotation (3, 3)) in the world frame."""


@dataclass
class ArmGoal:
    """Move one arm's tcp to `tcp` (3,) [m] at hand yaw `yaw` with hand ctrl `hand`; arrived
    within `tol` [m] of it, or, given `z_tol`, within `tol` horizontally and `z_tol` in height
    (what a person judges separately: lined up above an object, or down at its height)."""

    tcp: NDArray | Callable[[], NDArray]
    yaw: float
    hand: NDArray
    tol: float = ARRIVE_TOL
    z_tol: float | None = None


@dataclass
class DualPhase:
    """One goal per arm (None: hold the current command); ends when all have arrived and
    `dwell` s have passed, or after `timeout` s."""

    name: str
    goals: tuple[ArmGoal | None, ...]
    dwell: float = 0.0
    on_enter: Callable[[], None] | None = None
    timeout: float = np.inf


class BimanualExpert(PhasedExpert):
    """Callable obs -> action for a multi-arm env; subclasses fill in `plan()`."""

    def __init__(self, env: gym.Env) -> None:
        self.env: BimanualExpertScene = env.unwrapped
        self.layout = self.env.layout
        self.dt = self.env.control_dt
        self.n_arms = len(self.env.arms)
        robots = [a.robot for a in self.env.arms]
        self.open = [np.asarray(r.grasp.open_ctrl, dtype=float) for r in robots]
        self.close = [np.asarray(r.grasp.close_ctrl, dtype=float) for r in robots]
        self.release = [
            np.asarray(r.grasp.release_ctrl or r.grasp.open_ctrl, dtype=float) for r in robots
        ]
        self.r_grasp_ee = [
            mink.SO3.exp(np.asarray(r.grasp.grasp_rotvec, dtype=float)).as_matrix() for r in robots
        ]
        self.tcp_offset = [np.asarray(r.grasp.tcp_offset, dtype=float) for r in robots]
        self.hand_step = [
            HAND_RATE * (np.asarray(a.hand_high) - np.asarray(a.hand_low)) * self.dt
            for a in self.layout.arms
        ]
        homes = self.env.ik.fk([np.asarray(r.home_arm_q) for r in robots])
        self.home_tcp = [p + r @ o for (p, r), o in zip(homes, self.tcp_offset, strict=True)]
        self.home_yaw = []
        for (_, r_home), rg in zip(homes, self.r_grasp_ee, strict=True):
            g = r_home @ rg.T
            self.home_yaw.append(float(np.arctan2(g[1, 1], g[0, 1])))
        self.reset()

    def reset(self) -> None:
        """Forget the plan; the next call plans from the current state."""
        self.reset_plan()
        self.cmd: list[tuple[NDArray, NDArray, NDArray]] | None = None

    def plan(self) -> list[DualPhase]:
        raise NotImplementedError

    def needs_retry(self) -> bool:
        """Whether the current attempt has failed (a missed or dropped grasp); the task's
        expert says. On True (at most MAX_RETRIES times) the hands let go and back off, and
        the plan starts again from the state they leave."""
        return False

    def __call__(self, obs: Any = None) -> NDArray:
        if self.cmd is None:
            self.cmd = [(*self.env.ee_pose(i), self.open[i].copy()) for i in range(self.n_arms)]
            self.phases = self.plan()
        if self.index < len(self.phases):
            self._advance(self.phases[self.index])
        elif self.memo.get("replan"):
            self.phases, self.index = self.plan(), 0
            self.memo["replan"] = False
        if self.retries < MAX_RETRIES and not self.memo.get("replan") and self.needs_retry():
            self.retry()
        return self.layout.pack_arms(self.cmd).astype(np.float32)

    def retry(self) -> None:
        """Open both hands and back off 6 cm up (0.6 s), then plan again (`needs_retry`)."""
        self.memo = {"retries": self.retries + 1, "replan": True}
        goals = []
        for i, (pos, rot, _) in enumerate(self.cmd):
            g = rot @ self.r_grasp_ee[i].T
            tcp = pos + rot @ self.tcp_offset[i] + np.array([0.0, 0.0, 0.06])
            goals.append(ArmGoal(tcp, float(np.arctan2(g[1, 1], g[0, 1])), self.open[i], 0.05))
        self.phases = [DualPhase("let_go", tuple(goals), dwell=0.6, timeout=3.0)]
        self.index = 0
        self.timer = self.elapsed = 0.0

    def holds(self, obj: str, arm: int, point: NDArray | None = None) -> bool:
        """Whether `point` (default: `obj`'s centre) is within HELD_DIST of arm `arm`'s tcp."""
        p = self.env.object_pose(obj)[0] if point is None else point
        return bool(np.linalg.norm(p - self.env.tcp_position(arm)) <= HELD_DIST)

    # ------------------------------------------------------------------ helpers

    def grasp_yaw(self, arm: int, object_yaw: float, period: float) -> float:
        return closest_yaw(object_yaw, self.home_yaw[arm], period)

    def goal_rotation(self, arm: int, yaw: float) -> NDArray:
        return topdown_rotation(yaw) @ self.r_grasp_ee[arm]

    def _advance(self, ph: DualPhase) -> None:
        if self.timer == 0.0 and ph.on_enter is not None and not self.memo.get(ph.name):
            ph.on_enter()
            self.memo[ph.name] = True
        arrived = True
        for i, goal in enumerate(ph.goals):
            if goal is None:
                continue
            tcp = np.asarray(goal.tcp() if callable(goal.tcp) else goal.tcp, dtype=float)
            rot = self.goal_rotation(i, goal.yaw)
            pos, rot_c, hand, at_goal = move_command(
                self.cmd[i],
                (tcp - rot @ self.tcp_offset[i], rot, goal.hand),
                self.dt,
                self.hand_step[i],
            )
            self.cmd[i] = (pos, rot_c, hand)
            err = self.env.tcp_position(i) - tcp
            if goal.z_tol is None:
                near = np.linalg.norm(err) <= goal.tol
            else:
                near = np.linalg.norm(err[:2]) <= goal.tol and abs(err[2]) <= goal.z_tol
            arrived = arrived and at_goal and bool(near)
        self.tick(arrived, ph.dwell, ph.timeout)

    def holding(self) -> list[bool]:
        """Per arm, whether the current phase leaves it holding its command (no goal)."""
        if self.cmd is None or self.index >= len(self.phases):
            return [False] * self.n_arms
        return [g is None for g in self.phases[self.index].goals]

    def offset_in_hand(self, obj: str, arm: int) -> NDArray:
        """Where object `obj`'s centre sits relative to arm `arm`'s tcp now (3,) [m]."""
        p, _ = self.env.object_pose(obj)
        return p - self.env.tcp_position(arm)
