"""Scripted experts: privileged-state state machines that solve each task for every robot.

The expert plans a list of phases (tcp target, hand yaw, hand ctrl, dwell) from the object poses
and moves its *commanded* wrist pose towards each target at a bounded speed (<= MAX_SPEED m/s,
<= MAX_ANGULAR_SPEED rad/s) and the hand ctrl at a bounded rate, so that the command is smooth
enough for a human hand to imitate (it drives the synthetic operator). It reads only
`env.unwrapped`'s object poses, ee pose, robot spec and layout.

Grasp frame at yaw psi: z = -z_world (down), y (closing line) = (cos psi, sin psi, 0),
x = y cross z. The ee frame is the grasp frame rotated by the robot's `grasp.grasp_rotvec`
(identity for the 2F-85 and the Jaco; the Shadow hand pinches with its palm turned down).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mink
import numpy as np
from numpy.typing import NDArray

from oat_envs.tasks.base import quat_yaw

MAX_SPEED = 0.25  # m/s, commanded wrist translation
MAX_ANGULAR_SPEED = 1.2  # rad/s, commanded wrist rotation
HAND_RATE = 1.5  # hand ranges per second (full open->close in ~0.67 s)
ARRIVE_TOL = 0.01  # m, actual tcp within this of the target to finish a phase
MAX_RETRIES = 2  # new attempts after a missed or lost grasp
HELD_DIST = 0.08  # m, carrying: the object's centre farther than this from the tcp = not held
STACK_RELEASE_DZ = 0.0  # m, cube A released at its resting height on B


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


class ScriptedExpert:
    """Callable obs -> action; `reset()` before each episode (done lazily on a new episode)."""

    def __init__(self, env: gym.Env) -> None:
        self.env = env.unwrapped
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
        rotvec = dict(g.task_grasp_rotvec).get(self.env.task.name, g.grasp_rotvec)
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
        self.phases = []
        self.index = 0
        self.timer = 0.0
        self.elapsed = 0.0
        self.cmd_pos: NDArray | None = None
        self.cmd_rot: NDArray | None = None
        self.cmd_hand = self.open.copy()
        self.memo: dict[str, Any] = {}

    @property
    def done(self) -> bool:
        return bool(self.phases) and self.index >= len(self.phases)

    @property
    def phase_name(self) -> str:
        return self.phases[self.index].name if self.index < len(self.phases) else "done"

    def __call__(self, obs: Any = None) -> NDArray:
        if self.cmd_pos is None:
            pos, rot = self.env.ee_pose()
            self.cmd_pos, self.cmd_rot = pos, rot
            self.phases = self.plan()
        if self.index < len(self.phases):
            self._advance(self.phases[self.index])
            self._check_held()
        return self.layout.pack(self.cmd_pos, self.cmd_rot, self.cmd_hand).astype(np.float32)

    @property
    def retries(self) -> int:
        return int(self.memo.get("retries", 0))

    def retry(self) -> None:
        """Plan again from the current state (the hand opens on the way back to the object),
        counting the attempt: what a person does after a missed or dropped grasp."""
        self.memo = {"retries": self.retries + 1}
        self.phases = self.plan()
        self.index = 0
        self.timer = self.elapsed = 0.0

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
        # Bounded-speed motion of the commanded pose.
        delta = pos_goal - self.cmd_pos
        dist = float(np.linalg.norm(delta))
        step = MAX_SPEED * self.dt
        self.cmd_pos = pos_goal.copy() if dist <= step else self.cmd_pos + delta * (step / dist)
        r_err = mink.SO3.from_matrix(self.cmd_rot.T @ rot_goal).log()
        ang = float(np.linalg.norm(r_err))
        ang_step = MAX_ANGULAR_SPEED * self.dt
        frac = 1.0 if ang <= ang_step else ang_step / ang
        self.cmd_rot = self.cmd_rot @ mink.SO3.exp(r_err * frac).as_matrix()
        dh = np.clip(ph.hand - self.cmd_hand, -self.hand_step, self.hand_step)
        self.cmd_hand = self.cmd_hand + dh
        arrived = (
            dist <= step
            and frac == 1.0
            and np.allclose(self.cmd_hand, ph.hand)
            and np.linalg.norm(self.env.tcp_position() - tcp) <= ph.tol
        )
        self.elapsed += self.dt
        if arrived or self.timer > 0.0:
            self.timer += self.dt
        if (self.timer >= ph.dwell + self.dt - 1e-9 and arrived) or self.elapsed > ph.timeout:
            self.index += 1
            self.timer = 0.0
            self.elapsed = 0.0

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


class StackExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:
        from oat_envs.tasks.stack import CUBE_A_HALF, CUBE_B_HALF

        pick, yaw = self.pick_phases("cube_a", grasp_z=CUBE_A_HALF, yaw_period=np.pi / 2, lift=0.12)
        pb, _ = self.env.object_pose("cube_b")
        goal = pb + np.array([0.0, 0.0, CUBE_B_HALF + CUBE_A_HALF])
        return pick + self.place_phases(goal, yaw, release_dz=STACK_RELEASE_DZ)


class PickPlaceExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:
        from oat_envs.tasks.pick_place import BIN_FLOOR, OBJECT_HALF

        pick, yaw = self.pick_phases("object", grasp_z=OBJECT_HALF, yaw_period=np.pi / 2, lift=0.14)
        b = self.env.task.bin_position(self.env)
        goal = b + np.array([0.0, 0.0, 2 * BIN_FLOOR + OBJECT_HALF])
        return pick + self.place_phases(goal, yaw, release_dz=0.02)


class TakeKnifeExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:
        from oat_envs.tasks.take_knife import HANDLE_HALF

        # The closing line runs across the handle: the knife's yaw + 90 deg, mod pi for the
        # hand's symmetry, but the two choices differ for the arm (and for an asymmetric hand,
        # the Shadow hand, whose wrist sits to one side of the pinch): take the one the IK
        # reaches best, preferring the smaller wrist turn.
        pos, quat = self.env.object_pose("knife")
        at = np.array([pos[0], pos[1], max(HANDLE_HALF[2], self.robot.grasp.min_tcp_height)])
        base = self.grasp_yaw(quat_yaw(quat) + np.pi / 2, np.pi)
        costs = []
        for k, cand in enumerate((base, base + np.pi)):
            rot = topdown_rotation(cand) @ self.r_grasp_ee
            cost = self.env.ik.reachability(self.tcp_to_ee(at, rot), rot, self.dt)
            costs.append(cost + 0.002 * k)
        flip = (costs[1] < costs[0]) != bool(self.retries % 2)
        chosen = base + (np.pi if flip else 0.0)
        offset = chosen - quat_yaw(quat)
        pick, yaw = self.pick_phases(
            "knife", grasp_z=HANDLE_HALF[2], yaw_period=2 * np.pi, lift=0.24, yaw_offset=offset
        )
        pick[-1].dwell = 2.0  # hold it up until the episode ends
        return pick

    def __call__(self, obs: Any = None) -> NDArray:
        action = super().__call__(obs)
        # Missed the handle (nothing came up once the lift arrived): open, go back up and try
        # again with the other grasp yaw, as a person would.
        missed = self.phase_name == "lift" and self.timer > 0.3 and self.retries < MAX_RETRIES
        if missed and self.env.task.lift(self.env) < 0.03:
            self.retry()
        return action


EXPERTS: dict[str, type[ScriptedExpert]] = {
    "PickPlace": PickPlaceExpert,
    "TakeKnife": TakeKnifeExpert,
    "Stack": StackExpert,
}


def make_expert(env: gym.Env) -> ScriptedExpert:
    """The scripted expert for `env`'s task (any robot): a callable obs -> action."""
    name = env.unwrapped.task.name
    if name not in EXPERTS:
        raise ValueError(f"no expert for task {name!r}; experts exist for {sorted(EXPERTS)}")
    return EXPERTS[name](env)
