"""TakeKnife: a knife lies at a random yaw; grasp it by the handle and lift it >= 10 cm.

Success: the hand touches the handle, the knife touches nothing else (not the table), and the
handle is >= LIFT_HEIGHT above its resting height, for HOLD_STEPS consecutive control steps
(~1/3 s at 30 Hz). Orientation-critical: the hand must turn to the knife's yaw.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from oat_envs.tasks.base import PlacementSampler, Task, yaw_quat

if TYPE_CHECKING:
    from oat_envs.env import OatEnv

HANDLE_HALF = (0.055, 0.0125, 0.02)  # m; along the knife (x), across (y), up (z): a chunky handle
BLADE_HALF = (0.075, 0.016, 0.002)  # m; a flat blade, bottom flush with the handle's
LIFT_HEIGHT = 0.10  # m above the resting height
HOLD_STEPS = 10  # control steps (1/3 s at 30 Hz)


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

    def place(self, env: OatEnv, rng: np.random.Generator) -> None:
        xy, yaw = self.sampler.sample(rng)
        env.set_object_pose("knife", [*xy, HANDLE_HALF[2]], yaw_quat(yaw))

    def reset_counters(self) -> None:
        self._count = 0

    def held_by_handle(self, env: OatEnv) -> bool:
        """Hand touches the handle and the knife touches nothing but the hand."""
        knife = env.geom_ids("knife_handle", "knife_blade")
        if not env.contacts(env.hand_geoms, env.geom_ids("knife_handle")):
            return False
        d, m = env.data, env.model
        for i in range(d.ncon):
            g1, g2 = d.contact.geom1[i], d.contact.geom2[i]
            if (g1 in knife) != (g2 in knife):
                other = g2 if g1 in knife else g1
                if other not in env.hand_geoms and m.geom_bodyid[other] != m.body("knife").id:
                    return False
        return True

    def lift(self, env: OatEnv) -> float:
        """Handle height above its resting height [m]."""
        p, _ = env.object_pose("knife")
        return float(p[2] - HANDLE_HALF[2])

    def evaluate(self, env: OatEnv) -> tuple[bool, dict[str, float]]:
        p, _ = env.object_pose("knife")
        ok = self.lift(env) >= LIFT_HEIGHT and self.held_by_handle(env)
        self._count = self._count + 1 if ok else 0
        d_reach = float(np.linalg.norm(env.tcp_position() - p))
        terms = {
            "reward_reach": 0.1 * (1.0 - np.tanh(10.0 * d_reach)),
            "reward_lift": 0.2 * float(np.clip(self.lift(env) / LIFT_HEIGHT, 0.0, 1.0)),
        }
        return self._count >= HOLD_STEPS, terms
