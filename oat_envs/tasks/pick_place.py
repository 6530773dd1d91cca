"""PickPlace: move an object from its start region into a bin (a tray with low walls)."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.tasks.base import PlacementSampler, Scene, Task, add_free_box, yaw_quat
from oat_envs.tasks.expert import Phase, ScriptedExpert

OBJECT_HALF = 0.0225  # m, the cube's half size
BIN_INNER_HALF = 0.08  # m, half the inner side of the square bin
BIN_WALL = (0.005, 0.035)  # m, half thickness and half height of the walls
BIN_FLOOR = 0.004  # m, half thickness of the floor


class PickPlaceTask(Task):
    name = "PickPlace"
    description = "Pick up the blue cube and place it in the bin."
    horizon_s = 20.0
    object_names = ("object",)
    reward_term_names = ("reward_reach", "reward_place")
    settle_steps = 3  # consecutive steps in the bin, released [-]

    def __init__(self) -> None:
        self.sampler_obj = PlacementSampler((0.42, 0.6), (-0.22, -0.05), (-np.pi / 4, np.pi / 4))
        self.sampler_bin = PlacementSampler((0.45, 0.58), (0.1, 0.2))
        self._count = 0

    def add_objects(self, spec: mujoco.MjSpec) -> None:
        w = spec.worldbody
        add_free_box(w, "object", (OBJECT_HALF,) * 3, (0.15, 0.3, 0.85, 1.0), 0.08)
        tray = w.add_body(name="bin", pos=[0.5, 0.15, 0.0], mocap=True)
        box = mujoco.mjtGeom.mjGEOM_BOX
        rgba = [0.35, 0.35, 0.38, 1.0]
        outer = BIN_INNER_HALF + BIN_WALL[0]
        tray.add_geom(
            name="bin_floor",
            type=box,
            size=[outer, outer, BIN_FLOOR],
            pos=[0, 0, BIN_FLOOR],
            rgba=rgba,
        )
        for i, (dx, dy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
            size = [BIN_WALL[0], outer, BIN_WALL[1]] if dx else [outer, BIN_WALL[0], BIN_WALL[1]]
            tray.add_geom(
                name=f"bin_wall{i}",
                type=box,
                size=size,
                pos=[dx * outer, dy * outer, BIN_WALL[1]],
                rgba=rgba,
            )

    def place(self, scene: Scene, rng: np.random.Generator) -> None:
        xy, yaw = self.sampler_obj.sample(rng)
        bxy, _ = self.sampler_bin.sample(rng, avoid=[xy], min_distance=0.2)
        scene.set_object_pose("object", [*xy, OBJECT_HALF], yaw_quat(yaw))
        scene.data.mocap_pos[scene.model.body("bin").mocapid[0]] = [*bxy, 0.0]

    def bin_position(self, scene: Scene) -> NDArray:
        return scene.data.mocap_pos[scene.model.body("bin").mocapid[0]].copy()

    def in_bin(self, scene: Scene) -> bool:
        """Object centre inside the bin's inner square and below its rim."""
        p, _ = scene.object_pose("object")
        b = self.bin_position(scene)
        inside = np.all(np.abs(p[:2] - b[:2]) < BIN_INNER_HALF - 0.01)
        return bool(inside and p[2] < 2 * BIN_WALL[1])

    def reset_counters(self) -> None:
        self._count = 0

    def evaluate(self, scene: Scene) -> tuple[bool, dict[str, float]]:
        p, _ = scene.object_pose("object")
        ok = self.in_bin(scene) and not scene.hand_touches("object")
        self._count = self._count + 1 if ok else 0
        d_reach = float(np.linalg.norm(scene.tcp_position() - p))
        goal = self.bin_position(scene) + np.array([0.0, 0.0, 2 * BIN_FLOOR + OBJECT_HALF])
        d_goal = float(np.linalg.norm(p - goal))
        terms = {
            "reward_reach": 0.1 * (1.0 - np.tanh(10.0 * d_reach)),
            "reward_place": 0.2 * (1.0 - np.tanh(10.0 * d_goal)),
        }
        return self._count >= self.settle_steps, terms

    def extra_state_names(self) -> list[str]:
        return ["bin.x", "bin.y", "bin.z"]

    def extra_state(self, scene: Scene) -> NDArray:
        return self.bin_position(scene)


class PickPlaceExpert(ScriptedExpert):
    def plan(self) -> list[Phase]:

        pick, yaw = self.pick_phases("object", grasp_z=OBJECT_HALF, yaw_period=np.pi / 2, lift=0.14)
        b = self.env.task.bin_position(self.env)
        goal = b + np.array([0.0, 0.0, 2 * BIN_FLOOR + OBJECT_HALF])
        return pick + self.place_phases(goal, yaw, release_dz=0.02)
