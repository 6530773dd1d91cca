"""LiftBox (two arms): lift a long box level with both grippers, one at each end.

The box is 44 cm long: one gripper can hold it only near one end, where it tips (the test
`tests/oat_envs/test_bimanual.py` checks that one arm alone does not succeed). Success = the
box's centre at least `LIFT_HEIGHT` above its resting height, tilted less than `MAX_TILT`,
for `hold_steps` consecutive steps.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.tasks.base import PlacementSampler, Task, add_free_box, quat_yaw, yaw_quat
from oat_envs.tasks.bimanual import ArmGoal, BimanualExpert, BimanualScene, DualPhase
from oat_envs.tasks.handover import bar_point

BOX_HALF = (0.03, 0.22, 0.025)  # m: the box lies along its own y axis (low: it does not roll)
BOX_MASS = 0.5  # kg
GRASP_ALONG = 0.17  # m: the grasp points, at -/+ this along the box (arm0 / arm1 end)
LIFT_HEIGHT = 0.10  # m
MAX_TILT = np.deg2rad(8.0)  # rad
LIFT_STEPS = 4  # the expert lifts in this many stages ...
LIFT_STEP = (LIFT_HEIGHT + 0.05) / LIFT_STEPS  # ... of this height [m]
ALIGN_HEIGHT = 0.05  # m: the tcp this far above its grasp point puts the fingertips above the top
LANDED_HIGH = 0.012  # m: a tcp seen this far above its grasp point after the descent has a
# finger on the box's top edge (the fingers straddle the box only below it)
MAX_HOPS = 2  # per attempt: the hand lifted off the edge, lined up again and lowered
LANDING_TILT = np.deg2rad(4.0)  # rad: the box seen tipping this much while the open hands come
# down: a finger is pushing one of its top edges (it lies flat otherwise: < 0.5 deg)


def tilt(quat: NDArray) -> float:
    """Angle [rad] between the body's z axis and world z, from a (w, x, y, z) quaternion."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return float(np.arccos(np.clip(mat[8], -1.0, 1.0)))


class LiftBoxTask(Task):
    name = "LiftBox"
    description = "Lift the long box level with both grippers, one at each end."
    horizon_s = 20.0
    n_arms = 2
    object_names = ("box",)
    reward_term_names = ("reward_reach", "reward_lift")
    hold_steps = 10

    def __init__(self) -> None:
        self.sampler = PlacementSampler((0.45, 0.55), (-0.05, 0.05), (-0.15, 0.15))
        self._count = 0

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        add_free_box(spec.worldbody, "box", BOX_HALF, (0.8, 0.55, 0.2, 1.0), BOX_MASS)

    def place(self, scene: BimanualScene, rng: np.random.Generator) -> None:
        xy, yaw = self.sampler.sample(rng)
        scene.set_object_pose("box", [*xy, BOX_HALF[2]], yaw_quat(yaw))

    def reset_counters(self) -> None:
        self._count = 0

    def evaluate(self, scene: BimanualScene) -> tuple[bool, dict[str, float]]:
        p, q = scene.object_pose("box")
        lifted = p[2] - BOX_HALF[2]
        ok = lifted >= LIFT_HEIGHT and tilt(q) < MAX_TILT
        self._count = self._count + 1 if ok else 0
        d_reach = sum(
            float(np.linalg.norm(scene.tcp_position(arm) - bar_point(p, q, along)))
            for arm, along in ((0, -GRASP_ALONG), (1, GRASP_ALONG))
        )
        terms = {
            "reward_reach": 0.1 * (1.0 - np.tanh(5.0 * d_reach)),
            "reward_lift": 0.2
            * float(np.clip(lifted / LIFT_HEIGHT, 0.0, 1.0))
            * float(np.cos(min(tilt(q), np.pi / 2))),
        }
        return self._count >= self.hold_steps, terms


class LiftBoxExpert(BimanualExpert):
    """Both arms above their ends, down, close together, lift together at the same speed."""

    def plan(self) -> list[DualPhase]:
        pos, quat = self.env.object_pose("box")
        yaw = quat_yaw(quat)
        z = BOX_HALF[2]
        goals = []
        for arm, along in ((0, -GRASP_ALONG), (1, GRASP_ALONG)):
            at = bar_point(pos, quat, along)
            at[2] = z
            goals.append((at, self.grasp_yaw(arm, yaw, np.pi)))

        def both(
            dz: float, hands: list[NDArray], tol: float, z_tol: float | None = None
        ) -> tuple[ArmGoal, ...]:
            return tuple(
                ArmGoal(at + np.array([0.0, 0.0, dz]), y, h, tol, z_tol)
                for (at, y), h in zip(goals, hands, strict=True)
            )

        self.memo["grasp_along"] = (-GRASP_ALONG, GRASP_ALONG)
        self._goals = goals
        # The fingers lined up just clear of the box top (judged across, not in height), then
        # down in one short move until they are seen at the grasp height: a person does not
        # slide open fingers down onto an edge they can land on.
        self._landing = (
            DualPhase("align", both(ALIGN_HEIGHT, self.open, 0.008, 0.02), timeout=3.0),
            DualPhase("descend", both(0.0, self.open, 0.015, 0.008), timeout=2.0),
        )
        return [
            DualPhase("above", both(0.12, self.open, 0.02, 0.03), timeout=3.0),
            *self._landing,
            DualPhase("close", both(0.0, self.close, 0.05), dwell=0.6),
            # Up in steps, each waited for by both arms, so that the box stays level even
            # when one arm lags (a person lifts a bit, levels, lifts on).
            *(
                DualPhase("lift", both(k * LIFT_STEP, self.close, 0.015), timeout=2.0)
                for k in range(1, LIFT_STEPS)
            ),
            DualPhase("lift", both(LIFT_STEPS * LIFT_STEP, self.close, 0.03), dwell=1.0),
        ]

    def _advance(self, ph: DualPhase) -> None:
        """Before closing: a hand still high after the descent has a finger on the box's top
        edge (closing there grips the edge and slips when lifted). As a person does, that hand
        lifts off, lines up again and lowers (at most MAX_HOPS times), the other one waits.
        While coming down, the box seen tipping (a finger pushing a top edge; closing on the
        tipped box grips it askew and the lift fails) sends both hands up and down again (the
        same hops)."""
        tipping = ph.name == "descend" and tilt(self.env.object_pose("box")[1]) > LANDING_TILT
        if tipping and self._hop([True] * len(self._goals), replace_current=True):
            ph = self.phases[self.index]
        if ph.name == "close" and self.timer == 0.0 and self.elapsed == 0.0:
            high = [
                self.env.tcp_position(arm)[2] - at[2] > LANDED_HIGH
                for arm, (at, _) in enumerate(self._goals)
            ]
            if any(high) and self._hop(high, replace_current=False):
                ph = self.phases[self.index]
        super()._advance(ph)

    def _hop(self, hands: list[bool], replace_current: bool) -> bool:
        """Insert a hop of the `hands` (lift off, line up again, lower; the others wait) at the
        current phase, or in its place; False once this attempt has had MAX_HOPS."""
        hops = self.memo.get("hops", 0)
        if hops >= MAX_HOPS:
            return False
        self.memo["hops"] = hops + 1

        def only(goals: tuple[ArmGoal, ...]) -> tuple[ArmGoal | None, ...]:
            return tuple(g if h else None for g, h in zip(goals, hands, strict=True))

        align, descend = self._landing
        end = self.index + 1 if replace_current else self.index
        self.phases[self.index : end] = [
            DualPhase("hop", only(align.goals), timeout=align.timeout),
            DualPhase("descend", only(descend.goals), timeout=descend.timeout),
        ]
        self.timer = self.elapsed = 0.0
        return True

    def needs_retry(self) -> bool:
        """Lifting, a hand came off its end of the box or the box tipped."""
        if self.phase_name != "lift":
            return False
        p, q = self.env.object_pose("box")
        held = all(
            self.holds("box", arm, bar_point(p, q, along))
            for arm, along in enumerate(self.memo["grasp_along"])
        )
        return not held or tilt(q) > 2 * MAX_TILT
