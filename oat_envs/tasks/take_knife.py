"""TakeKnife: a knife lies at a random yaw; grasp it by the handle and lift it >= 10 cm.

Success: the hand touches the handle, the knife touches nothing else (not the table), and the
handle is >= LIFT_HEIGHT above its resting height, for HOLD_STEPS consecutive control steps
(~1/3 s at 30 Hz). Orientation-critical: the hand must turn to the knife's yaw.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.tasks.base import PlacementSampler, Scene, Task, quat_yaw, yaw_quat
from oat_envs.tasks.expert import MAX_RETRIES, Phase, ScriptedExpert, topdown_rotation

HANDLE_HALF = (0.055, 0.0125, 0.02)  # m; along the knife (x), across (y), up (z): a chunky handle
BLADE_HALF = (0.075, 0.016, 0.002)  # m; a flat blade, bottom flush with the handle's
LIFT_HEIGHT = 0.10  # m above the resting height
HOLD_STEPS = 10  # control steps (1/3 s at 30 Hz)
STUCK_ABOVE = 0.03  # m: a tcp this far above the grasp height when the close begins did not
# get down to the handle


class TakeKnifeTask(Task):
    name = "TakeKnife"
    description = "Grasp the knife by its handle and lift it off the table."
    horizon_s = 15.0
    object_names = ("knife",)
    reward_term_names = ("reward_reach", "reward_lift")

    def __init__(self) -> None:
        self.sampler = PlacementSampler((0.42, 0.56), (-0.15, 0.15), (-np.pi, np.pi))
        self._count = 0

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name="knife", pos=[0.5, 0.0, HANDLE_HALF[2]])
        body.add_freejoint(name="knife_joint")
        box = mujoco.mjtGeom.mjGEOM_BOX
        body.add_geom(
            name="knife_handle",
            type=box,
            size=list(HANDLE_HALF),
            rgba=[0.35, 0.2, 0.1, 1.0],
            mass=0.06,
            friction=[1.2, 0.005, 0.0001],
            condim=4,
        )
        body.add_geom(
            name="knife_blade",
            type=box,
            size=list(BLADE_HALF),
            pos=[HANDLE_HALF[0] + BLADE_HALF[0], 0.0, -HANDLE_HALF[2] + BLADE_HALF[2]],
            rgba=[0.8, 0.82, 0.85, 1.0],
            mass=0.02,
            friction=[0.8, 0.005, 0.0001],
        )

    def place(self, scene: Scene, rng: np.random.Generator) -> None:
        xy, yaw = self.sampler.sample(rng)
        scene.set_object_pose("knife", [*xy, HANDLE_HALF[2]], yaw_quat(yaw))

    def reset_counters(self) -> None:
        self._count = 0

    def held_by_handle(self, scene: Scene) -> bool:
        """Hand touches the handle and the knife touches nothing but the hand."""
        knife = scene.geom_ids("knife_handle", "knife_blade")
        if not scene.contacts(scene.hand_geoms, scene.geom_ids("knife_handle")):
            return False
        d, m = scene.data, scene.model
        for i in range(d.ncon):
            g1, g2 = d.contact.geom1[i], d.contact.geom2[i]
            if (g1 in knife) != (g2 in knife):
                other = g2 if g1 in knife else g1
                if other not in scene.hand_geoms and m.geom_bodyid[other] != m.body("knife").id:
                    return False
        return True

    def lift(self, scene: Scene) -> float:
        """Handle height above its resting height [m]."""
        p, _ = scene.object_pose("knife")
        return float(p[2] - HANDLE_HALF[2])

    def evaluate(self, scene: Scene) -> tuple[bool, dict[str, float]]:
        p, _ = scene.object_pose("knife")
        ok = self.lift(scene) >= LIFT_HEIGHT and self.held_by_handle(scene)
        self._count = self._count + 1 if ok else 0
        d_reach = float(np.linalg.norm(scene.tcp_position() - p))
        terms = {
            "reward_reach": 0.1 * (1.0 - np.tanh(10.0 * d_reach)),
            "reward_lift": 0.2 * float(np.clip(self.lift(scene) / LIFT_HEIGHT, 0.0, 1.0)),
        }
        return self._count >= HOLD_STEPS, terms


class TakeKnifeExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:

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
        # The hand never got down to the handle (the arm held up short of it, e.g. its wrist
        # on the table at this grasp yaw): try the other yaw rather than close in the air.
        blocked = self.phase_name == "close" and self.timer == 0.0 and self.retries < MAX_RETRIES
        if blocked and self.env.tcp_position()[2] > self.phases[self.index].tcp[2] + STUCK_ABOVE:
            self.retry()
        return action
