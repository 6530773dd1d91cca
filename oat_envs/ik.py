"""Differential IK for the arm with mink: wrist (ee site) pose target -> arm joint targets.

Each control step runs up to `IKConfig.iterations` QP iterations (FrameTask + PostureTask,
configuration and velocity limits, the arm links and hand base kept above the table plane)
starting from the previous commanded configuration, so the command is smooth and independent
of tracking errors; it stops early once the target is reached (`converged_tolerance`), which
is most steps of a slow or held motion. Only the arm dofs move: IK runs on its own arm-only
model (`arm_only_model`: the robot + table with every non-arm joint removed, so the hand is
rigid at its zero pose or, with its fingers kept, the open one; no object is present).
Limited arm joints with more than a turn of range are kept within home +- pi
(`IKConfig.max_turn_from_home`).

Such a joint window (or a joint's own limit) can trap the local QP: a far target winds a joint
onto its bound, and a later target whose short way round runs through that bound leaves the arm
stuck there, centimetres off (seen with grasp-oriented homes, issue 12). So when the target is
not reached, a joint is at a bound and the error has stopped falling for `IKConfig.stall_steps`
steps, the IK solves the target afresh from home (inside every window, on home's IK branch) and
moves the arm there in joint space (velocity- and table-limited, no frame task), then tracks
from there. Away from a bound nothing changes: the posture pull stays weak.

The QP is mink's (`mink.build_ik` with the same tasks and limits gives the same step, tested)
but assembled here for speed: the arm's joints are hinges, so the configuration and velocity
limits are one box on dq (built from arrays fixed at construction), and the QP goes straight
to daqp without qpsolvers' generic conversion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class IKConfig:
    """IK settings.

    Attributes:
        iterations: QP solves per control step.
        position_cost, orientation_cost: FrameTask weights [1/m], [1/rad].
        posture_cost: PostureTask weight on the arm joints (pulls towards home) [1/rad].
        damping: Levenberg-Marquardt damping of the solve.
        min_table_distance: the link geoms keep at least this from the table (plane) [m].
        reach_tolerance: (position [m], rotation [rad]) below which the target counts as reached.
        converged_tolerance: (position [m], rotation [rad]) below which no further iteration
            runs in the step (the target is reached; the posture task has no effect on a
            6-dof arm).
        max_turn_from_home: an arm joint whose range is wider than home +- this (the UR5e's
            +-2 pi joints) is kept within home +- this [rad]: with a full turn of slack the IK
            can end at a pose a whole turn from home on some joint, kinematically the same, but
            the simulated arm would have to unwind it. Unlimited joints (the Jaco's continuous
            ones) are left free: narrowing them slowed the Jaco's way home past 3 s.
        stall_steps, stall_fraction: the target counts as stuck behind a bound once a joint is
            within `bound_margin` [rad] of its (window) bound, the target is not reached and the
            error (position [m] + 0.1 m/rad x rotation) has fallen by less than this fraction
            of itself over `stall_steps` control steps (an arm creeping along a bound at a few
            mm per step from half a metre away is stuck too); the arm is then re-seeded if a
            fresh solve from home gets closer than it by `stall_progress` [m] (else it stays).
        reseed_steps: control steps of the fresh solve from home (at the velocity limits) that
            gives the re-seed configuration.
    """

    iterations: int = 4
    position_cost: float = 1.0
    orientation_cost: float = 1.0
    posture_cost: float = 1e-3
    damping: float = 1e-4
    min_table_distance: float = 0.002
    reach_tolerance: tuple[float, float] = (0.005, np.deg2rad(2.0))
    converged_tolerance: tuple[float, float] = (1e-5, np.deg2rad(0.005))
    max_turn_from_home: float = np.pi
    stall_steps: int = 5
    stall_fraction: float = 0.1
    stall_progress: float = 1e-3
    bound_margin: float = 0.05
    reseed_steps: int = 90

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        if self.stall_steps < 1 or self.reseed_steps < 1:
            raise ValueError(
                f"stall_steps and reseed_steps must be >= 1, got {self.stall_steps}, "
                f"{self.reseed_steps}"
            )


@dataclass(frozen=True)
class IKResult:
    """Outcome of one control step of IK: arm q (n_arm,) [rad], errors [m], [rad]."""

    arm_q: NDArray
    position_error: float
    rotation_error: float
    reachable: bool


def _subtree(body: mujoco.MjsBody) -> list[mujoco.MjsBody]:
    out = [body]
    for child in body.bodies:
        out.extend(_subtree(child))
    return out


def _freeze_hand_pose(spec: mujoco.MjSpec, bodies: list[mujoco.MjsBody], hand_q: dict) -> None:
    """Set each body's spec pose to the one it has at joint angles `hand_q` (others 0), so
    that deleting its joints leaves it there instead of at zero."""
    model = spec.compile()
    data = mujoco.MjData(model)
    for name, q in hand_q.items():
        data.qpos[model.joint(name).qposadr[0]] = q
    mujoco.mj_kinematics(model, data)
    for b in bodies:
        if b.frame is not None:
            raise ValueError(f"body {b.name!r} is in a frame: its hand pose cannot be frozen")
        i = model.body(b.name).id
        p = model.body_parentid[i]
        rot_p = data.xmat[p].reshape(3, 3)
        quat = np.zeros(4)
        conj = np.zeros(4)
        mujoco.mju_negQuat(conj, data.xquat[p])
        mujoco.mju_mulQuat(quat, conj, data.xquat[i])
        b.pos = rot_p.T @ (data.xpos[i] - data.xpos[p])
        b.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        b.quat = quat


def arm_only_model(
    spec: mujoco.MjSpec, arm_joint_names: tuple[str, ...], hand_q: dict | None = None
) -> mujoco.MjModel:
    """Compile `spec` with every joint but the arm's removed (with what refers to them).

    With `hand_q` ({joint name: angle [rad or m]}, joints not listed at 0) the hand becomes
    rigid at that pose and its fingers' geoms are kept: the env passes the open pose for hands
    whose long open fingers reach below the palm (`RobotSpec.ik_fingers_above_table`), so the
    table-plane limit keeps them above the table too (a hand pushed down on them would sink
    them into the table top). Without it the fingers' geoms are removed (the hand at its zero
    pose): table avoidance applies to the arm, the wrist and the rigid palm/gripper base, and
    the fingers touch the table physically.
    """
    keep = set(arm_joint_names)
    finger_bodies = {}
    for j in spec.joints:
        if j.name not in keep and j.type != mujoco.mjtJoint.mjJNT_FREE:
            for b in _subtree(j.parent):
                finger_bodies[b.name] = b
    if hand_q is not None:
        _freeze_hand_pose(spec, list(finger_bodies.values()), hand_q)
    else:
        for b in finger_bodies.values():
            for g in list(b.geoms):
                spec.delete(g)
    for eq in list(spec.equalities):
        spec.delete(eq)
    for act in list(spec.actuators):
        if act.target not in keep:
            spec.delete(act)
    for ten in list(spec.tendons):
        spec.delete(ten)
    for ex in list(spec.excludes) + list(spec.pairs):
        spec.delete(ex)
    for j in list(spec.joints):
        if j.name not in keep:
            spec.delete(j)
    for key in list(spec.keys):
        spec.delete(key)
    return spec.compile()


class TablePlaneLimit(mink.Limit):
    """Listed geoms stay above a horizontal plane: the table top, extended beyond the table.

    For each geom within `detection_distance` of the plane, its lowest point p (from
    `mj_geomDistance`) may approach by at most `gain` of the gap to `margin` per solve:
    -J_z(p) dq <= gain * (distance - margin), so it slows down as it comes (the servos then
    follow without overshoot). Below the margin the bound turns negative and lifts the geom
    back to it (at most `max_rise` per solve, so the QP stays feasible).
    mink's CollisionAvoidanceLimit is not used: it divides that bound by dt although the QP
    variable is the displacement dq (so it allows 1/dt times the gap), and below the
    minimum it only stops further approach, so linearisation error accumulates into
    centimetres of penetration over a few seconds of pushing.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        geoms: list[int],
        plane: int,
        margin: float = 0.002,
        detection_distance: float = 0.1,
        gain: float = 0.05,
        max_rise: float = 0.002,
    ) -> None:
        if model.geom_type[plane] != mujoco.mjtGeom.mjGEOM_PLANE:
            raise ValueError(f"geom {plane} is not a plane")
        self.model = model
        self.geoms = np.asarray(geoms, dtype=int)
        self.plane = plane
        self.margin = margin
        self.distmax = margin + detection_distance
        self.gain = gain
        self.max_rise = max_rise
        self._rbound = model.geom_rbound[self.geoms]
        self._z_index = 3 * self.geoms + 2  # the geoms' z in geom_xpos.ravel()
        self._bodies = model.geom_bodyid[self.geoms]
        self._fromto = np.zeros(6)
        self._jac = np.zeros((3, model.nv))

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        del dt  # a bound on the displacement, not on the velocity
        m, d = self.model, configuration.data
        xpos = d.geom_xpos.ravel()
        height = xpos[self._z_index] - xpos[3 * self.plane + 2]
        near = np.flatnonzero(height - self._rbound <= self.distmax)  # bounding-sphere cull
        rows, bounds = [], []
        for i in near:
            dist = mujoco.mj_geomDistance(
                m, d, int(self.geoms[i]), self.plane, self.distmax, self._fromto
            )
            if dist >= self.distmax:
                continue
            mujoco.mj_jac(m, d, self._jac, None, self._fromto[:3], int(self._bodies[i]))
            rows.append(-self._jac[2].copy())  # (nv,): the lowest point's upward motion
            gap = dist - self.margin
            bounds.append(self.gain * gap if gap >= 0.0 else max(gap, -self.max_rise))
        if not rows:
            return mink.Constraint()
        return mink.Constraint(G=np.array(rows), h=np.array(bounds))


class ArmIK:
    """mink IK on the env's own model (a private MjData; the simulation is never touched)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        ee_site: str,
        arm_joint_names: tuple[str, ...],
        home_arm_q: NDArray,
        velocity_limits: tuple[float, ...],
        link_geoms: list[int],
        table_plane: int | None,
        config: IKConfig | None = None,
    ) -> None:
        self.model = model
        self.config = config or IKConfig()
        self.configuration = mink.Configuration(model)
        self.arm_qpos_adr = np.array([model.joint(j).qposadr[0] for j in arm_joint_names])
        self.arm_dof_adr = np.array([model.joint(j).dofadr[0] for j in arm_joint_names])
        self.home_arm_q = np.asarray(home_arm_q, dtype=float)
        c = self.config
        self.frame_task = mink.FrameTask(
            ee_site, "site", position_cost=c.position_cost, orientation_cost=c.orientation_cost
        )
        posture_cost = np.zeros(model.nv)
        posture_cost[self.arm_dof_adr] = c.posture_cost
        self.posture_task = mink.PostureTask(model, cost=posture_cost)
        if model.nv != len(arm_joint_names):
            raise ValueError(
                f"the IK model must have only the arm's {len(arm_joint_names)} dofs, has "
                f"{model.nv}; build it with arm_only_model()"
            )
        self._limit_turns(np.asarray(arm_joint_names), self.config.max_turn_from_home)
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, dict(zip(arm_joint_names, velocity_limits, strict=True))),
        ]
        self.table_limit: TablePlaneLimit | None = None
        if link_geoms and table_plane is not None:
            self.table_limit = TablePlaneLimit(
                model, link_geoms, table_plane, margin=c.min_table_distance
            )
            self.limits.append(self.table_limit)
        self.ee_site_id = model.site(ee_site).id
        self._q = np.zeros(model.nq)
        self._posture_q = np.zeros(model.nq)
        # Fixed parts of the QP: hinge arm joints, so q and dq share indices.
        hinge = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        if model.nq != model.nv or any(int(t) not in hinge for t in model.jnt_type):
            raise ValueError("the IK model's joints must all be hinges or slides")
        limited = model.jnt_limited.astype(bool)
        lim = self.limits[0]  # mink.ConfigurationLimit: its gain and margin, reused
        self._q_low = np.where(limited, lim.lower, -np.inf)
        self._q_high = np.where(limited, lim.upper, np.inf)
        self._limit_gain = lim.gain
        self._v_max = np.zeros(model.nv)
        self._v_max[self.arm_dof_adr] = velocity_limits
        self._posture_w = posture_cost  # (nv,) the PostureTask's cost
        self._eye_nv = np.eye(model.nv)
        self.iterations_run = 0  # QP solves since construction (benchmarks read it)
        self.failed_solves = 0  # QPs daqp found infeasible (the step then holds still)
        self.reseeds = 0  # times the arm was re-seeded from home (stuck at a bound)
        self._clear_stall()

    def _clear_stall(self) -> None:
        self._stall_ref = math.inf  # error at the start of the current no-progress run
        self._stall_count = 0
        self._reseed_target: tuple[NDArray, NDArray] | None = None  # target last re-seeded for
        self._escape_q: NDArray | None = None  # joint-space goal while re-seeding
        self._escape_ref = math.inf
        self._escape_count = 0

    def _limit_turns(self, arm_joint_names: NDArray, turn: float) -> None:
        """Narrow the IK model's wider joint ranges to home +- `turn` (see IKConfig)."""
        m = self.model
        for name, home in zip(arm_joint_names, self.home_arm_q, strict=True):
            j = m.joint(str(name)).id
            if m.jnt_limited[j]:
                m.jnt_range[j] = (
                    max(home - turn, m.jnt_range[j, 0]),
                    min(home + turn, m.jnt_range[j, 1]),
                )

    def reset(self, arm_q: NDArray) -> None:
        """Start from arm configuration `arm_q` (n_arm,) [rad]."""
        self._q = np.zeros(self.model.nq)
        self._q[self.arm_qpos_adr] = arm_q
        posture = np.zeros(self.model.nq)
        posture[self.arm_qpos_adr] = self.home_arm_q
        self.posture_task.set_target(posture)
        self._clear_stall()

    def reachability(
        self, position: NDArray, rotation: NDArray, dt: float, steps: int = 60
    ) -> float:
        """Residual pose error [m + 0.1 m/rad] after `steps` IK steps from home; state restored.

        Lets a planner choose between equivalent targets (e.g. grasp yaws) by which the arm
        can actually reach within its limits and clear of the table.
        """
        res, _ = self._solve_from_home(position, rotation, dt, steps)
        return res.position_error + 0.1 * res.rotation_error

    def _solve_from_home(
        self, position: NDArray, rotation: NDArray, dt: float, steps: int
    ) -> tuple[IKResult, NDArray]:
        """Track the target for up to `steps` control steps from home (stopping once converged:
        a converged `_track` runs no QP, so the rest would not move), leaving the command as it
        was; (the result, the configuration (nq,) reached)."""
        saved = self._q.copy()
        self._q = np.zeros(self.model.nq)
        self._q[self.arm_qpos_adr] = self.home_arm_q
        conv_p, conv_r = self.config.converged_tolerance
        for _ in range(steps):
            res = self._track(position, rotation, dt)
            if res.position_error <= conv_p and res.rotation_error <= conv_r:
                break
        reached, self._q = self._q, saved
        return res, reached

    @property
    def arm_q(self) -> NDArray:
        """The last commanded arm configuration (n_arm,) [rad]."""
        return self._q[self.arm_qpos_adr].copy()

    def fk(self, arm_q: NDArray) -> tuple[NDArray, NDArray]:
        """ee site (position (3,), rotation (3, 3)) for arm configuration arm_q (n_arm,)."""
        q = np.zeros(self.model.nq)
        q[self.arm_qpos_adr] = arm_q
        self.configuration.update(q)
        return self._site_pose()

    def _site_pose(self) -> tuple[NDArray, NDArray]:
        d = self.configuration.data
        return d.site_xpos[self.ee_site_id].copy(), d.site_xmat[self.ee_site_id].reshape(
            3, 3
        ).copy()

    def qp_step(self, dt: float, joint_target: NDArray | None = None) -> NDArray:
        """One QP iteration at the current configuration: the displacement dq (nv,) [rad].

        min |W_f (J_f dq + e_f)|^2 + |W_p (dq + e_p)|^2 + damping |dq|^2
        s.t. box(config limits, velocity limits * dt), table-plane rows.
        With `joint_target` (nq,): min |dq - (joint_target - q)|^2 under the same constraints
        (the re-seed's joint-space move; no frame task).
        """
        conf = self.configuration
        q = conf.data.qpos
        if joint_target is None:
            w_jac, w_err, mu = self.frame_task.compute_qp_residual(conf)  # (6, nv), (6,), float
            post_err = self._posture_w * (q - self.posture_task.target_q)  # weighted e_p, gain 1
            h_mat = w_jac.T @ w_jac + (self.config.damping + mu) * self._eye_nv
            h_mat.flat[:: self.model.nv + 1] += self._posture_w**2
            c = -(w_err @ w_jac) + self._posture_w * post_err
        else:
            h_mat = (1.0 + self.config.damping) * self._eye_nv
            c = q - joint_target
        step = self._v_max * dt
        upper = np.minimum(step, self._limit_gain * (self._q_high - q))
        lower = np.maximum(-step, -self._limit_gain * (q - self._q_low))
        table = (
            self.table_limit.compute_qp_inequalities(conf, dt)
            if self.table_limit is not None
            else mink.Constraint()
        )
        if table.inactive:
            a_mat = np.zeros((0, self.model.nv))
            b_up, b_low = upper, lower
        else:
            a_mat = table.G
            b_up = np.concatenate([upper, table.h])
            b_low = np.concatenate([lower, np.full(table.h.shape[0], -1e30)])
        sense = np.zeros(b_up.shape[0], dtype=np.intc)
        dq, _, exitflag, _ = daqp.solve(h_mat, c, a_mat, b_up, b_low, sense)
        if exitflag <= 0 or not math.isfinite(float(dq.sum())):  # NaN/inf propagate
            self.failed_solves += 1
            return np.zeros(self.model.nv)
        return dq

    def mink_qp_step(self, dt: float) -> NDArray:
        """`qp_step` through mink's generic `solve_ik` (same tasks and limits): the reference
        that tests and benchmarks compare the assembled QP with."""
        vel = mink.solve_ik(
            self.configuration,
            [self.frame_task, self.posture_task],
            dt,
            solver="daqp",
            damping=self.config.damping,
            limits=self.limits,
        )
        return vel * dt

    def _pose_error(self, position: NDArray, rotation: NDArray) -> tuple[float, float]:
        """(position [m], rotation [rad]) error of the ee site at the current configuration."""
        d = self.configuration.data
        dp = d.site_xpos[self.ee_site_id] - position
        # trace(R^T R_target) = sum(R * R_target), elementwise (site_xmat is R row-major)
        cos = (float(d.site_xmat[self.ee_site_id] @ rotation.reshape(9)) - 1.0) / 2.0
        return math.sqrt(float(dp @ dp)), math.acos(min(1.0, max(-1.0, cos)))

    def solve(self, position: NDArray, rotation: NDArray, dt: float) -> IKResult:
        """One control step: move the commanded arm q towards the ee target.

        Args:
            position: (3,) target ee position [m], robot base (= world) frame.
            rotation: (3, 3) target ee rotation.
            dt: control period [s]; the velocity limits bound the motion within it.

        Normally a few QP iterations of the frame task (`_track`); while re-seeding (the arm
        was stuck at a joint bound short of the target, module docstring) a joint-space move
        towards the configuration a fresh solve from home reaches.
        """
        if self._escape_q is not None:
            return self._escape_step(position, rotation, dt)
        res = self._track(position, rotation, dt)
        self._watch_stall(res, position, rotation, dt)
        return res

    def _result(
        self, position: NDArray, rotation: NDArray, errors: tuple[float, float] | None = None
    ) -> IKResult:
        """The step's result; `errors` is the current configuration's `_pose_error` where the
        caller has it already."""
        pos_err, rot_err = errors if errors is not None else self._pose_error(position, rotation)
        tol_p, tol_r = self.config.reach_tolerance
        return IKResult(
            arm_q=self.arm_q,
            position_error=pos_err,
            rotation_error=rot_err,
            reachable=bool(pos_err <= tol_p and rot_err <= tol_r),
        )

    def _track(self, position: NDArray, rotation: NDArray, dt: float) -> IKResult:
        """Up to `iterations` frame-task QP iterations from the last command."""
        conf = self.configuration
        # The configuration is left at the last command by the previous `_track` (most steps):
        # its kinematics are then current and are not recomputed. Whatever else moved it
        # (`fk`, a solve from home, a re-seed step, `reset`) left another qpos.
        if not np.array_equal(conf.data.qpos, self._q):
            conf.update(self._q)
        sub_dt = dt / self.config.iterations
        conv_p, conv_r = self.config.converged_tolerance
        pos_err, rot_err = self._pose_error(position, rotation)
        for i in range(self.config.iterations):
            if pos_err <= conv_p and rot_err <= conv_r:
                break
            if i == 0:  # the target only matters to a QP iteration (most steps have none)
                self._set_frame_target(position, rotation)
            conf.update(conf.data.qpos + self.qp_step(sub_dt))  # hinges: q + dq
            self.iterations_run += 1
            pos_err, rot_err = self._pose_error(position, rotation)
        self._q = conf.data.qpos.copy()
        return self._result(position, rotation, (pos_err, rot_err))

    def _set_frame_target(self, position: NDArray, rotation: NDArray) -> None:
        """The frame task's target pose: what `mink.SE3.from_rotation_and_translation(
        mink.SO3.from_matrix(rotation), position)` gives (the same `mju_mat2Quat`), written
        straight into the 7-vector without mink's intermediate objects and copies."""
        wxyz_xyz = np.empty(7)
        mujoco.mju_mat2Quat(wxyz_xyz[:4], np.ascontiguousarray(rotation, dtype=float).ravel())
        wxyz_xyz[4:] = position
        self.frame_task.set_target(mink.SE3(wxyz_xyz=wxyz_xyz))

    def _at_bound(self) -> bool:
        """Whether an arm joint of the command is within `bound_margin` of its (window) bound."""
        q, m = self._q, self.config.bound_margin
        return bool(np.any((q - self._q_low < m) | (self._q_high - q < m)))

    def _watch_stall(self, res: IKResult, position: NDArray, rotation: NDArray, dt: float) -> None:
        """Count steps stuck at a bound short of the target; re-seed after `stall_steps`."""
        c = self.config
        err = res.position_error + 0.1 * res.rotation_error
        if res.reachable or not self._at_bound():
            self._stall_ref, self._stall_count = err, 0
            return
        if err < (1.0 - c.stall_fraction) * self._stall_ref:
            self._stall_ref, self._stall_count = err, 0
            return
        self._stall_count += 1
        if self._stall_count < c.stall_steps:
            return
        self._stall_count, self._stall_ref = 0, err
        last = self._reseed_target
        if (
            last is not None
            and np.allclose(last[0], position, atol=1e-3)
            and np.allclose(last[1], rotation, atol=1e-3)
        ):
            return  # this target was re-seeded for already: the fresh solve is no better
        self._reseed_target = (np.array(position, float), np.array(rotation, float))
        fresh, goal = self._solve_from_home(position, rotation, dt, c.reseed_steps)
        if fresh.position_error + 0.1 * fresh.rotation_error < err - c.stall_progress:
            self._escape_q = goal
            self._escape_ref, self._escape_count = math.inf, 0
            self.reseeds += 1

    def _escape_step(self, position: NDArray, rotation: NDArray, dt: float) -> IKResult:
        """One control step of the joint-space move to the re-seed configuration; it ends there,
        or after `stall_steps` steps without getting `stall_progress` rad closer."""
        conf, goal, c = self.configuration, self._escape_q, self.config
        conf.update(self._q)
        sub_dt = dt / c.iterations
        for _ in range(c.iterations):
            conf.update(conf.data.qpos + self.qp_step(sub_dt, joint_target=goal))
            self.iterations_run += 1
        self._q = conf.data.qpos.copy()
        left = float(np.max(np.abs(self._q - goal)))
        if left < 1e-3:
            self._escape_q = None
        elif left < self._escape_ref - c.stall_progress:
            self._escape_ref, self._escape_count = left, 0
        else:
            self._escape_count += 1
            if self._escape_count >= c.stall_steps:
                self._escape_q = None
        return self._result(position, rotation)
