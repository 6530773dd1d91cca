"""`OatEnv`: one Gymnasium env class for every task x robot, driven by a wrist pose + hand ctrl.

    action ──layout.unpack──▶ (wrist pos, wrist rot, hand ctrl)
        wrist pose ──mink IK (ArmIK)──▶ arm joint targets ─┐
        hand ctrl ──────────────────────────────────────────┴▶ position servos ─▶ n x mj_step

Observation (dict): `agent_pos` = [arm q, hand q, ee pos (3), ee quat (4, w x y z)] with names
in `agent_pos_names`; `environment_state` = object poses (+ task extras), names in
`environment_state_names`; `pixels` = {camera: (H, W, 3) uint8} when obs_type is
"pixels_agent_pos". `info`: `is_success`, one entry per dense reward term, `ik_position_error`
[m], `ik_rotation_error` [rad], `ik_reachable`. reward = float(is_success) + sum(terms).

Actions outside `action_space` are clipped to it, entry by entry (the wrist position to the
workspace box POSITION_LOW..POSITION_HIGH, the rotation entries to [-1, 1], the hand to its
ctrlrange); the clipped rotation columns are then orthonormalised (Gram-Schmidt). A non-finite
entry (NaN, inf), a wrong shape or a degenerate rotation (a zero or a parallel column) raises
ValueError naming it. The IK keeps every arm link and the hand base (and, for the
Allegro and LEAP, the fingers at their open pose) above the table plane (z = 0, extended
beyond the table), so no action sequence drives the arm under the table, and each limited arm
joint within home +- pi (`IKConfig.max_turn_from_home`); an arm stuck at such a bound short
of its target is re-seeded from home (`oat_envs/ik.py`), so it always finds its way back.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.action import ActionLayout
from oat_envs.ik import ArmIK, IKConfig, arm_only_model
from oat_envs.robots import ROBOTS
from oat_envs.scene import CAMERA_NAMES, CONTROL_DT, build_scene, subtree_geoms
from oat_envs.tasks import make_task
from oat_envs.tasks.base import Task

ObsType = Literal["state", "pixels_agent_pos"]
OBS_TYPES: tuple[str, ...] = ("state", "pixels_agent_pos")
RENDER_MODES: tuple[str | None, ...] = ("rgb_array", "human", None)


def check_env_args(task: Task | str, obs_type: str, render_mode: str | None) -> Task:
    """The task (made from its name if given one), after checking obs_type and render_mode;
    shared by the single- and two-arm envs."""
    if obs_type not in OBS_TYPES:
        raise ValueError(f"unknown obs_type {obs_type!r}; valid: {list(OBS_TYPES)}")
    if render_mode not in RENDER_MODES:
        raise ValueError(f"unknown render_mode {render_mode!r}; valid: {list(RENDER_MODES)}")
    return make_task(task) if isinstance(task, str) else task


DEFAULT_CAMERA_HEIGHT = 96
DEFAULT_CAMERA_WIDTH = 128
POSITION_LOW = (-0.4, -0.9, -0.1)  # m; action_space bounds of the wrist position
POSITION_HIGH = (1.0, 0.9, 1.1)


class ActionBox(gym.spaces.Box):
    """The action Box; `sample()` returns valid actions (every arm's 6D rotation orthonormal).

    A uniform sample of the 6 rotation entries can be degenerate (near-parallel columns),
    which `step` rejects; each is therefore projected onto a rotation (Gram-Schmidt).
    """

    def __init__(
        self, low: NDArray, high: NDArray, rotation_slices: tuple[slice, ...] = (), **kwargs: Any
    ) -> None:
        kwargs.setdefault("dtype", np.float32)
        dtype = kwargs["dtype"]
        super().__init__(low=np.asarray(low, dtype), high=np.asarray(high, dtype), **kwargs)
        self.rotation_slices = tuple(rotation_slices)

    @classmethod
    def for_layout(cls, layout: ActionLayout, low: NDArray, high: NDArray) -> ActionBox:
        """The Box of `layout` within (low, high), each arm's `ee_rot6d` block projected."""
        rot = tuple(s for k, s in layout.blocks.items() if k.endswith("/ee_rot6d"))
        return cls(low, high, rotation_slices=rot)

    def sample(self, mask: Any = None, probability: Any = None) -> NDArray:
        a = super().sample(mask=mask, probability=probability)
        for rot in self.rotation_slices:
            a[rot] = self._orthonormal(a[rot])
        return a

    def _orthonormal(self, r6: NDArray) -> NDArray:
        for _ in range(100):
            c1, c2 = r6[:3].astype(np.float64), r6[3:].astype(np.float64)
            n1 = np.linalg.norm(c1)
            if n1 > 1e-3:
                x = c1 / n1
                y = c2 - (x @ c2) * x
                ny = np.linalg.norm(y)
                if ny > 0.2 * max(np.linalg.norm(c2), 1e-9) and ny > 1e-3:
                    return np.concatenate([x, y / ny]).astype(r6.dtype)
            r6 = self.np_random.uniform(-1.0, 1.0, 6).astype(r6.dtype)
        raise RuntimeError("could not sample a valid rotation")  # practically unreachable


class OatEnv(gym.Env):
    """A task performed by a robot arm + hand on a table (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(
        self,
        task: Task | str = "Stack",
        robot: str = "ur5e_2f85",
        obs_type: ObsType = "state",
        cameras: tuple[str, ...] = CAMERA_NAMES,
        camera_height: int = DEFAULT_CAMERA_HEIGHT,
        camera_width: int = DEFAULT_CAMERA_WIDTH,
        render_mode: str | None = None,
        ik_config: IKConfig | None = None,
    ) -> None:
        task = check_env_args(task, obs_type, render_mode)
        cameras = tuple(cameras)
        bad = [c for c in cameras if c not in CAMERA_NAMES]
        if bad or not cameras:
            raise ValueError(f"unknown cameras {bad or cameras}; valid: {list(CAMERA_NAMES)}")
        if camera_height <= 0 or camera_width <= 0:
            raise ValueError(f"camera size must be positive, got {camera_height}x{camera_width}")
        self.task = task
        self.robot = ROBOTS.get_spec(robot)
        self.obs_type = obs_type
        self.cameras = cameras
        self.camera_height = int(camera_height)
        self.camera_width = int(camera_width)
        self.render_mode = render_mode
        self.layout = ActionLayout((self.robot.action_layout,))  # one arm: arm0
        self.task_description = task.description
        self.control_dt = CONTROL_DT  # s (30 Hz)
        self.n_substeps = self.robot.physics_substeps  # MuJoCo steps of CONTROL_DT / this

        spec = build_scene(
            self.robot, max_render_size=(max(480, camera_height), max(640, camera_width))
        )
        task.add_objects(spec)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model

        r = self.robot
        self._arm_qadr = np.array([m.joint(j).qposadr[0] for j in r.arm_joint_names])
        self._hand_qadr = np.array([m.joint(j).qposadr[0] for j in r.hand_joint_names])
        self._arm_act = np.array([m.actuator(a).id for a in r.arm_actuator_names])
        self._hand_act = np.array([m.actuator(a).id for a in r.hand_actuator_names])
        self._ee_site = m.site(r.ee_site).id
        hand_root = m.site_bodyid[self._ee_site]
        self._hand_geoms = subtree_geoms(m, hand_root)
        self._hand_geom_set = set(self._hand_geoms)
        self._table_geom = m.geom("table").id
        ik_spec = build_scene(self.robot, render_lod=False)
        # The table's top face as a plane, extended beyond the table (IK model only): every
        # link from the second arm joint on, and the hand base (the fingers too where the robot
        # asks, frozen at the open pose), stays above it. Behind or beside the table an arm that
        # dipped below z = 0 would come back under the table.
        ik_spec.worldbody.add_geom(
            name="table_plane", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0]
        )
        hand_q = np.asarray(r.hand_q_matrix) @ r.grasp.open_ctrl + r.hand_q_offset
        ik_model = arm_only_model(
            ik_spec,
            r.arm_joint_names,
            dict(zip(r.hand_joint_names, hand_q, strict=True))
            if r.ik_fingers_above_table
            else None,
        )
        links_root = ik_model.jnt_bodyid[ik_model.joint(r.arm_joint_names[1]).id]
        ik_geoms = subtree_geoms(ik_model, links_root)
        self._index_objects()
        self._home_qpos = m.qpos0.copy()
        self._home_qpos[self._arm_qadr] = r.home_arm_q
        self.ik = ArmIK(
            ik_model,
            r.ee_site,
            r.arm_joint_names,
            np.asarray(r.home_arm_q),
            r.arm_joint_velocity_limits,
            link_geoms=ik_geoms,
            table_plane=ik_model.geom("table_plane").id,
            config=ik_config,
        )
        self.tcp_offset = np.asarray(r.grasp.tcp_offset, dtype=float)

        # Names of the observation vectors (derived from the model, never typed twice).
        self.agent_pos_names: list[str] = (
            [f"{j}.pos" for j in r.arm_joint_names]
            + [f"{j}.pos" for j in r.hand_joint_names]
            + ["ee.x", "ee.y", "ee.z", "ee.qw", "ee.qx", "ee.qy", "ee.qz"]
        )
        self._build_spaces()

    def _index_objects(self) -> None:
        """Addresses of the task's free objects in the model (qpos, qvel, geoms)."""
        m = self.model
        self._obj_body = {n: m.body(n).id for n in self.task.object_names}
        self._obj_qadr = {n: m.jnt_qposadr[m.body_jntadr[b]] for n, b in self._obj_body.items()}
        self._obj_dadr = {n: m.jnt_dofadr[m.body_jntadr[b]] for n, b in self._obj_body.items()}
        self._obj_geoms = {
            n: {g for g in range(m.ngeom) if m.geom_bodyid[g] == b}
            for n, b in self._obj_body.items()
        }
        # qpos entries of every object's pose (pos 3 + quat 4), in object_names order
        self._obj_pose_qadr = np.array(
            [self._obj_qadr[n] + k for n in self.task.object_names for k in range(7)], dtype=int
        )

    def _build_spaces(self) -> None:
        """The environment_state names, the action and observation spaces (after
        `layout`, `agent_pos_names`, `obs_type` and the cameras are set)."""
        task = self.task
        self.environment_state_names: list[str] = [
            f"{n}.{c}" for n in task.object_names for c in ("x", "y", "z", "qw", "qx", "qy", "qz")
        ] + task.extra_state_names()
        self.reward_term_names: tuple[str, ...] = task.reward_term_names

        self.action_space = ActionBox.for_layout(
            self.layout, *self.layout.bounds(POSITION_LOW, POSITION_HIGH)
        )
        self._action_low = self.action_space.low.astype(np.float64)
        self._action_high = self.action_space.high.astype(np.float64)
        obs_spaces: dict[str, gym.Space] = {
            "agent_pos": gym.spaces.Box(
                -np.inf, np.inf, (len(self.agent_pos_names),), dtype=np.float64
            ),
            "environment_state": gym.spaces.Box(
                -np.inf, np.inf, (len(self.environment_state_names),), dtype=np.float64
            ),
        }
        if self.obs_type == "pixels_agent_pos":
            obs_spaces["pixels"] = gym.spaces.Dict(
                {
                    c: gym.spaces.Box(0, 255, (self.camera_height, self.camera_width, 3), np.uint8)
                    for c in self.cameras
                }
            )
        self.observation_space = gym.spaces.Dict(obs_spaces)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._viewer = None

    # ------------------------------------------------------------------ state access

    def set_object_pose(self, name: str, pos: NDArray, quat: NDArray) -> None:
        """Place free object `name` at pos (3,) [m], quat (4,) (w x y z); zero its velocity."""
        a = self._obj_qadr[name]
        self.data.qpos[a : a + 3] = pos
        self.data.qpos[a + 3 : a + 7] = np.asarray(quat) / np.linalg.norm(quat)
        d = self._obj_dadr[name]
        self.data.qvel[d : d + 6] = 0.0

    def object_pose(self, name: str) -> tuple[NDArray, NDArray]:
        """(position (3,) [m], quaternion (4,) w x y z) of object `name`."""
        a = self._obj_qadr[name]
        return self.data.qpos[a : a + 3].copy(), self.data.qpos[a + 3 : a + 7].copy()

    def object_velocity(self, name: str) -> NDArray:
        """Linear velocity (3,) [m/s] of object `name`."""
        d = self._obj_dadr[name]
        return self.data.qvel[d : d + 3].copy()

    def ee_pose(self, arm: int = 0) -> tuple[NDArray, NDArray]:
        """Current ee site (position (3,) [m], rotation (3, 3)) in the robot base frame. `arm`
        is there so one- and two-arm envs are read alike (`BimanualEnv.ee_pose(arm)`); this
        env has arm 0 only."""
        if arm != 0:
            raise IndexError(f"arm {arm}: this env has one arm (arm 0)")
        s = self._ee_site
        return self.data.site_xpos[s].copy(), self.data.site_xmat[s].reshape(3, 3).copy()

    def tcp_position(self) -> NDArray:
        """Grasp centre (3,) [m]: the ee pose applied to the robot's tcp_offset."""
        s = self._ee_site  # read in place: ee_pose's copies are not needed here
        return self.data.site_xmat[s].reshape(3, 3) @ self.tcp_offset + self.data.site_xpos[s]

    def contacts(self, geoms_a: set[int], geoms_b: set[int]) -> bool:
        """Whether any active contact joins a geom of `geoms_a` and one of `geoms_b`."""
        d = self.data
        if not d.ncon:
            return False
        c = d.contact  # the ncon active contacts; read each column once, as Python ints
        for g1, g2 in zip(c.geom1.tolist(), c.geom2.tolist(), strict=True):
            if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b):
                return True
        return False

    def hand_touches(self, obj: str) -> bool:
        """Whether the hand touches object `obj` (or a set of geoms, see `geom_ids`)."""
        return self.contacts(self._hand_geom_set, self._obj_geoms[obj])

    def geom_ids(self, *names: str) -> set[int]:
        return {self.model.geom(n).id for n in names}

    @property
    def hand_geoms(self) -> set[int]:
        return set(self._hand_geom_set)

    @property
    def table_geoms(self) -> set[int]:
        return {self._table_geom}

    # ------------------------------------------------------------------ gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Home the robot, open the hand and place the objects from the seed."""
        super().reset(seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self._home_qpos
        hand_open = np.asarray(self.robot.grasp.open_ctrl, dtype=float)
        d.qpos[self._hand_qadr] = self.robot.hand_q_from_ctrl(hand_open)
        self.task.reset_counters()
        self.task.place(self, self.np_random)
        d.ctrl[self._arm_act] = self.robot.home_arm_q
        d.ctrl[self._hand_act] = hand_open
        mujoco.mj_forward(m, d)
        self.ik.reset(d.qpos[self._arm_qadr])
        # Let the objects settle on the table with the robot holding still.
        mujoco.mj_step(m, d, self.n_substeps * 3)
        self.task.reset_counters()
        success, terms = self.task.evaluate(self)
        pos, rot = self.ee_pose()
        info = {
            "is_success": bool(success),
            **{k: float(v) for k, v in terms.items()},
            "ik_position_error": 0.0,
            "ik_rotation_error": 0.0,
            "ik_reachable": True,
        }
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), info

    def step(self, action: NDArray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Apply one 30 Hz action: [wrist pos (3), wrist rot6 (6), hand ctrl (n)]."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._action_low.shape or not np.isfinite(a).all():
            self.layout.unpack(a)  # raises the layout's ValueError naming the bad entries
        a = np.minimum(np.maximum(a, self._action_low), self._action_high)  # clip to the Box
        pos, rot, hand = self.layout.unpack(a)  # ValueError on a degenerate rotation
        m, d = self.model, self.data
        ik = self.ik.solve(pos, rot, self.control_dt)
        d.ctrl[self._arm_act] = ik.arm_q
        d.ctrl[self._hand_act] = hand
        mujoco.mj_step(m, d, self.n_substeps)
        if not math.isfinite(d.qpos.sum()):  # NaN/inf propagate into the sum
            raise RuntimeError(
                "simulation diverged (non-finite qpos); this is a bug: report the seed and actions"
            )
        success, terms = self.task.evaluate(self)
        reward = float(success) + float(sum(terms.values()))
        info = {
            "is_success": bool(success),
            **{k: float(v) for k, v in terms.items()},
            "ik_position_error": ik.position_error,
            "ik_rotation_error": ik.rotation_error,
            "ik_reachable": ik.reachable,
        }
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, False, False, info

    # ------------------------------------------------------------------ observation

    def agent_pos(self) -> NDArray:
        """(n,) [arm q, hand q, ee pos, ee quat (w x y z)], names in `agent_pos_names`."""
        d, s = self.data, self._ee_site
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, d.site_xmat[s])  # read in place (concatenate copies)
        return np.concatenate(
            [d.qpos[self._arm_qadr], d.qpos[self._hand_qadr], d.site_xpos[s], quat]
        )

    def environment_state(self) -> NDArray:
        """(m,) object poses [pos (3), quat (4)] per object + task extras."""
        return np.concatenate([self.data.qpos[self._obj_pose_qadr], self.task.extra_state(self)])

    def _get_obs(self) -> dict[str, Any]:
        obs: dict[str, Any] = {
            "agent_pos": self.agent_pos(),
            "environment_state": self.environment_state(),
        }
        if self.obs_type == "pixels_agent_pos":
            obs["pixels"] = {
                c: self.render_camera(c, self.camera_height, self.camera_width)
                for c in self.cameras
            }
        return obs

    # ------------------------------------------------------------------ rendering

    def render_camera(self, camera: str, height: int, width: int) -> NDArray:
        """(height, width, 3) uint8 image from `camera`; one Renderer per size, reused."""
        key = (int(height), int(width))
        if key not in self._renderers:
            self._renderers[key] = mujoco.Renderer(self.model, height=key[0], width=key[1])
        r = self._renderers[key]
        r.update_scene(self.data, camera=camera)
        return r.render().copy()

    def render(self) -> NDArray | None:
        """rgb_array: the front camera image (H, W, 3) uint8; human: sync a passive viewer."""
        if self.render_mode == "rgb_array":
            return self.render_camera("front", self.camera_height, self.camera_width)
        if self.render_mode == "human":
            if self._viewer is None:
                try:
                    import mujoco.viewer

                    self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
                except Exception as e:  # no display: say what to do instead
                    raise RuntimeError(
                        f"render_mode='human' needs a display ({e}); use render_mode='rgb_array'"
                    ) from e
            self._viewer.sync()
        return None

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
