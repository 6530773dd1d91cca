"""`BimanualEnv`: a task performed by two arms + hands on one table, driven by two wrist poses.

    action ──layout.unpack_arms──▶ per arm (wrist pos, wrist rot, hand ctrl)
        both wrist poses ──one mink QP (MultiArmIK)──▶ both arms' joint targets ─┐
        hand ctrls ─────────────────────────────────────────────────────────────┴▶ servos

The action is the arms' blocks concatenated (`layout.blocks`: `arm0/ee_pos`, `arm0/ee_rot6d`,
`arm0/hand`, `arm1/...`); positions are in the world frame (the set-up's base frame: table
top at z = 0, the bases at the near edge, the table along +x). Observation as `OatEnv`'s, with
`agent_pos` = per arm [arm q, hand q, ee pos, ee quat] (names prefixed `arm0.` ...) and the
cameras `front`, `arm0_wrist`, `arm1_wrist`. `info` has the IK errors of each arm
(`arm0.ik_position_error` ...), their worst (`ik_position_error` ...), and
`arm_clearance` [m] (the smallest distance between the arms' IK geoms).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.env import (
    DEFAULT_CAMERA_HEIGHT,
    DEFAULT_CAMERA_WIDTH,
    OatEnv,
    ObsType,
    check_env_args,
)
from oat_envs.ik import IKConfig, arm_only_model
from oat_envs.ik_multi import ArmChain, MultiArmIK
from oat_envs.robots import BIMANUAL_ROBOTS, DEFAULT_BIMANUAL_ROBOT
from oat_envs.scene import N_SUBSTEPS, TIMESTEP, configure_scene, subtree_geoms
from oat_envs.tasks.base import Task

FRONT_CAMERA = ((1.6, 0.0, 0.95), (0.3, 0.0, 0.12))  # m: (eye, target), to see both arms


class BimanualEnv(OatEnv):
    """Two arms + hands on one table (see the module docstring). Reuses `OatEnv`'s object
    access, observation assembly and rendering; the robot, IK, reset and step are its own."""

    def __init__(
        self,
        task: Task | str = "Handover",
        robot: str = DEFAULT_BIMANUAL_ROBOT,
        obs_type: ObsType = "state",
        cameras: tuple[str, ...] | None = None,
        camera_height: int = DEFAULT_CAMERA_HEIGHT,
        camera_width: int = DEFAULT_CAMERA_WIDTH,
        render_mode: str | None = None,
        ik_config: IKConfig | None = None,
    ) -> None:
        task = check_env_args(task, obs_type, render_mode)
        self.bimanual = BIMANUAL_ROBOTS.get_spec(robot)
        self.arms = self.bimanual.arms
        self._camera_names = {"front": "front"} | {
            f"{a.name}_wrist": f"{a.name}/wrist" for a in self.arms
        }
        cameras = tuple(self._camera_names) if cameras is None else tuple(cameras)
        bad = [c for c in cameras if c not in self._camera_names]
        if bad or not cameras:
            raise ValueError(f"unknown cameras {bad or cameras}; valid: {list(self._camera_names)}")
        if camera_height <= 0 or camera_width <= 0:
            raise ValueError(f"camera size must be positive, got {camera_height}x{camera_width}")
        self.task = task
        self.robot = self.arms[0].robot  # the arms' (identical) robot, for the grasp constants
        self.obs_type = obs_type
        self.cameras = cameras
        self.camera_height = int(camera_height)
        self.camera_width = int(camera_width)
        self.render_mode = render_mode
        self.layout = self.bimanual.action_layout
        self.task_description = task.description
        self.control_dt = TIMESTEP * N_SUBSTEPS
        self.n_substeps = N_SUBSTEPS

        self.model = self._scene(max(480, camera_height), max(640, camera_width), task).compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qadr = [
            np.array([m.joint(j).qposadr[0] for j in a.arm_joint_names]) for a in self.arms
        ]
        self._hand_qadr = [
            np.array([m.joint(j).qposadr[0] for j in a.hand_joint_names]) for a in self.arms
        ]
        self._arm_act = [
            np.array([m.actuator(n).id for n in a.arm_actuator_names]) for a in self.arms
        ]
        self._hand_act = [
            np.array([m.actuator(n).id for n in a.hand_actuator_names]) for a in self.arms
        ]
        self._ee_sites = [m.site(a.ee_site).id for a in self.arms]
        self._hand_geom_sets = [set(subtree_geoms(m, m.site_bodyid[s])) for s in self._ee_sites]
        self._arm_geom_sets = [
            set(subtree_geoms(m, m.body(a.prefix + "base").id)) for a in self.arms
        ]
        self._hand_geom_set = set().union(*self._hand_geom_sets)
        self._table_geom = m.geom("table").id
        self._index_objects()
        self._home_qpos = m.qpos0.copy()
        for a, adr in zip(self.arms, self._arm_qadr, strict=True):
            self._home_qpos[adr] = a.robot.home_arm_q
        self.ik = self._build_ik(ik_config)
        self.tcp_offsets = [np.asarray(a.robot.grasp.tcp_offset, dtype=float) for a in self.arms]
        self.tcp_offset = self.tcp_offsets[0]

        self.agent_pos_names: list[str] = [
            f"{a.name}.{n}"
            for a in self.arms
            for n in (
                [f"{j}.pos" for j in a.robot.arm_joint_names]
                + [f"{j}.pos" for j in a.robot.hand_joint_names]
                + ["ee.x", "ee.y", "ee.z", "ee.qw", "ee.qx", "ee.qy", "ee.qz"]
            )
        ]
        self._build_spaces()

    # ------------------------------------------------------------------ construction

    def _scene(self, height: int, width: int, task: Task | None, lod: bool = True) -> mujoco.MjSpec:
        spec = self.bimanual.build_spec()
        configure_scene(spec, f"oat_{self.bimanual.name}", (height, width), lod, *FRONT_CAMERA)
        if task is not None:
            task.add_objects(spec)
        return spec

    def _build_ik(self, config: IKConfig | None) -> MultiArmIK:
        joints = tuple(j for a in self.arms for j in a.arm_joint_names)
        ik_spec = self._scene(480, 640, None, lod=False)
        # The table top as a plane (IK model only), as for one arm (`OatEnv`).
        ik_spec.worldbody.add_geom(
            name="table_plane", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0]
        )
        # Each hand rigid at its open pose (as for one arm): its fingers' geoms stay, above
        # the table plane and clear of the other arm.
        hand_q = {}
        for a in self.arms:
            r = a.robot
            q_open = np.asarray(r.hand_q_matrix) @ r.grasp.open_ctrl + r.hand_q_offset
            hand_q |= dict(zip(a.hand_joint_names, q_open, strict=True))
        ik_model = arm_only_model(ik_spec, joints, hand_q)
        chains = []
        for a in self.arms:
            # Every link from the second joint on and the (open, rigid) hand stay above the
            # table plane and clear of the other arms.
            upper_root = ik_model.jnt_bodyid[ik_model.joint(a.arm_joint_names[1]).id]
            chains.append(
                ArmChain(
                    ee_site=a.ee_site,
                    joint_names=a.arm_joint_names,
                    home_q=tuple(a.robot.home_arm_q),
                    velocity_limits=tuple(a.robot.arm_joint_velocity_limits),
                    link_geoms=tuple(subtree_geoms(ik_model, upper_root)),
                    arm_geoms=tuple(subtree_geoms(ik_model, upper_root)),
                )
            )
        return MultiArmIK(ik_model, chains, ik_model.geom("table_plane").id, config)

    # ------------------------------------------------------------------ state access

    def ee_pose(self, arm: int = 0) -> tuple[NDArray, NDArray]:
        """Arm `arm`'s ee site (position (3,) [m], rotation (3, 3)) in the world frame."""
        s = self._ee_sites[arm]
        return self.data.site_xpos[s].copy(), self.data.site_xmat[s].reshape(3, 3).copy()

    def tcp_position(self, arm: int = 0) -> NDArray:
        """Arm `arm`'s grasp centre (3,) [m]."""
        p, r = self.ee_pose(arm)
        return p + r @ self.tcp_offsets[arm]

    def hand_touches(self, obj: str, arm: int | None = None) -> bool:
        """Whether hand `arm` (any hand when None) touches object `obj`."""
        hands = self._hand_geom_set if arm is None else self._hand_geom_sets[arm]
        return self.contacts(hands, self._obj_geoms[obj])

    def arm_geoms(self, arm: int) -> set[int]:
        """The collidable geoms of arm `arm` (arm links and hand) in the env model."""
        return set(self._arm_geom_sets[arm])

    def arm_contacts(self) -> int:
        """Active contacts between geoms of two different arms (0 when they never touch)."""
        d = self.data
        owner = {g: i for i, s in enumerate(self._arm_geom_sets) for g in s}
        n = 0
        for i in range(d.ncon):
            a, b = owner.get(d.contact.geom1[i]), owner.get(d.contact.geom2[i])
            n += a is not None and b is not None and a != b
        return n

    # ------------------------------------------------------------------ gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Home both arms, open the hands and place the objects from the seed."""
        gym.Env.reset(self, seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self._home_qpos
        for a, hq, act in zip(self.arms, self._hand_qadr, self._hand_act, strict=True):
            hand_open = np.asarray(a.robot.grasp.open_ctrl, dtype=float)
            d.qpos[hq] = a.robot.hand_q_from_ctrl(hand_open)
            d.ctrl[act] = hand_open
        for a, act in zip(self.arms, self._arm_act, strict=True):
            d.ctrl[act] = a.robot.home_arm_q
        self.task.reset_counters()
        self.task.place(self, self.np_random)
        mujoco.mj_forward(m, d)
        self.ik.reset([d.qpos[adr] for adr in self._arm_qadr])
        for _ in range(self.n_substeps * 3):
            mujoco.mj_step(m, d)
        self.task.reset_counters()
        success, terms = self.task.evaluate(self)
        info = {"is_success": bool(success), **{k: float(v) for k, v in terms.items()}}
        info |= self._ik_info(None)
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), info

    def step(self, action: NDArray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one 30 Hz action: per arm [wrist pos (3), wrist rot6 (6), hand ctrl (n)]."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._action_low.shape or not np.isfinite(a).all():
            self.layout.unpack_arms(a)  # raises the layout's ValueError naming the bad entries
        a = np.minimum(np.maximum(a, self._action_low), self._action_high)  # clip to the Box
        commands = self.layout.unpack_arms(a)  # ValueError on a degenerate rotation
        m, d = self.model, self.data
        results = self.ik.solve([(p, r) for p, r, _ in commands], self.control_dt)
        for (_, _, hand), res, aa, ha in zip(
            commands, results, self._arm_act, self._hand_act, strict=True
        ):
            d.ctrl[aa] = res.arm_q
            d.ctrl[ha] = hand  # within its ctrl range: the action was clipped to the Box
        mujoco.mj_step(m, d, self.n_substeps)
        if not math.isfinite(d.qpos.sum()):  # NaN/inf propagate into the sum
            raise RuntimeError(
                "simulation diverged (non-finite qpos); this is a bug: report the seed and actions"
            )
        success, terms = self.task.evaluate(self)
        reward = float(success) + float(sum(terms.values()))
        info = {"is_success": bool(success), **{k: float(v) for k, v in terms.items()}}
        info |= self._ik_info(results)
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, False, False, info

    def _ik_info(self, results: list | None) -> dict[str, Any]:
        info: dict[str, Any] = {}
        for i, a in enumerate(self.arms):
            r = None if results is None else results[i]
            info[f"{a.name}.ik_position_error"] = 0.0 if r is None else r.position_error
            info[f"{a.name}.ik_rotation_error"] = 0.0 if r is None else r.rotation_error
            info[f"{a.name}.ik_reachable"] = True if r is None else r.reachable
        info["ik_position_error"] = max(info[f"{a.name}.ik_position_error"] for a in self.arms)
        info["ik_rotation_error"] = max(info[f"{a.name}.ik_rotation_error"] for a in self.arms)
        info["ik_reachable"] = all(info[f"{a.name}.ik_reachable"] for a in self.arms)
        return info

    # ------------------------------------------------------------------ observation

    def agent_pos(self) -> NDArray:
        """Per arm [arm q, hand q, ee pos, ee quat (w x y z)], names in `agent_pos_names`."""
        d = self.data
        parts = []
        for i in range(len(self.arms)):
            pos, rot = self.ee_pose(i)
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, rot.reshape(-1))
            parts.append(
                np.concatenate([d.qpos[self._arm_qadr[i]], d.qpos[self._hand_qadr[i]], pos, quat])
            )
        return np.concatenate(parts)

    def render_camera(self, camera: str, height: int, width: int) -> NDArray:
        """(height, width, 3) uint8 image from `camera` (`front`, `arm0_wrist`, ...)."""
        return super().render_camera(self._camera_names.get(camera, camera), height, width)
