"""Stack: put cube A onto cube B; success = A resting on B, released, stable."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from oat_envs.tasks.base import PlacementSampler, Scene, Task, add_free_box, yaw_quat
from oat_envs.tasks.expert import Phase, ScriptedExpert

CUBE_A_HALF = 0.02  # m
CUBE_B_HALF = 0.025  # m
STACK_RELEASE_DZ = 0.0  # m, the expert releases cube A at its resting height on B


class StackTask(Task):
    name = "Stack"
    description = "Pick up the red cube and stack it on top of the green cube."
    horizon_s = 20.0
    object_names = ("cube_a", "cube_b")
    reward_term_names = ("reward_reach", "reward_align")
    stable_steps = 5  # consecutive control steps A must rest on B, released [-]

    def __init__(self) -> None:
        self.sampler_a = PlacementSampler((0.42, 0.58), (-0.20, -0.02), (-np.pi / 4, np.pi / 4))
        self.sampler_b = PlacementSampler((0.42, 0.58), (0.04, 0.20), (-np.pi / 4, np.pi / 4))
        self._count = 0

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        w = spec.worldbody
        add_free_box(w, "cube_a", (CUBE_A_HALF,) * 3, (0.85, 0.15, 0.15, 1.0), 0.08)
        add_free_box(w, "cube_b", (CUBE_B_HALF,) * 3, (0.15, 0.7, 0.2, 1.0), 0.15)

    def place(self, scene: Scene, rng: np.random.Generator) -> None:
        xy_a, yaw_a = self.sampler_a.sample(rng)
        xy_b, yaw_b = self.sampler_b.sample(rng, avoid=[xy_a], min_distance=0.12)
        scene.set_object_pose("cube_a", [*xy_a, CUBE_A_HALF], yaw_quat(yaw_a))
        scene.set_object_pose("cube_b", [*xy_b, CUBE_B_HALF], yaw_quat(yaw_b))

    def reset_counters(self) -> None:
        self._count = 0

    def a_on_b(self, scene: Scene) -> bool:
        """A's centre above B's top face (within 1 cm of resting height, 2 cm laterally)."""
        return _a_on_b(scene.object_pose("cube_a")[0], scene.object_pose("cube_b")[0])

    def evaluate(self, scene: Scene) -> tuple[bool, dict[str, float]]:
        pa, _ = scene.object_pose("cube_a")
        pb, _ = scene.object_pose("cube_b")
        resting = (
            _a_on_b(pa, pb)
            and not scene.hand_touches("cube_a")
            and math.hypot(*scene.object_velocity("cube_a").tolist()) < 0.05
            and pb[2] < CUBE_B_HALF + 0.005
        )
        self._count = self._count + 1 if resting else 0
        pa_l, (bx, by, bz) = pa.tolist(), pb.tolist()
        d_reach = math.dist(scene.tcp_position().tolist(), pa_l)
        d_goal = math.dist(pa_l, (bx, by, bz + (CUBE_A_HALF + CUBE_B_HALF)))  # A resting on B
        terms = {
            "reward_reach": 0.1 * (1.0 - math.tanh(10.0 * d_reach)),
            "reward_align": 0.2 * (1.0 - math.tanh(10.0 * d_goal)),
        }
        return self._count >= self.stable_steps, terms

    def extra_state_names(self) -> list[str]:
        return []


def _a_on_b(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Cube A (centre pa) on cube B (centre pb): see `StackTask.a_on_b` (Python floats: numpy's
    per-call overhead was a visible part of the env step)."""
    dz = pa[2] - pb[2] - (CUBE_A_HALF + CUBE_B_HALF)
    return math.hypot(pa[0] - pb[0], pa[1] - pb[1]) < CUBE_B_HALF and abs(dz) < 0.01


class StackExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:

        pick, yaw = self.pick_phases("cube_a", grasp_z=CUBE_A_HALF, yaw_period=np.pi / 2, lift=0.12)
        pb, _ = self.env.object_pose("cube_b")
        goal = pb + np.array([0.0, 0.0, CUBE_B_HALF + CUBE_A_HALF])
        return pick + self.place_phases(goal, yaw, release_dz=STACK_RELEASE_DZ)
