"""Differential IK for several arms at once: one mink configuration, one QP per iteration.

Beside `oat_envs.ik` (the single-arm `ArmIK`, whose model builder, config and result types
this reuses): one `FrameTask` per arm's ee site and one `PostureTask`, stacked into the same
QP with the configuration and velocity limits of every arm's joints, every arm's links kept
above the table plane (`ik.TablePlaneLimit`, as the single arm), and collision avoidance
*between the arms* (`mink.CollisionAvoidanceLimit` on every pair of an arm0 geom and an arm1
geom; mink's bound is looser than it says, see `TablePlaneLimit`, so the clearance is
generous and `tests/oat_envs/test_bimanual.py` checks the simulated arms never touch). The
model is the arm-only scene (`arm_only_model` with all arms' joints), so the hands are rigid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.ik import IKConfig, IKResult, TablePlaneLimit

ARM_CLEARANCE = 0.02  # m: the arms' collision geoms keep at least this from each other
ARM_DETECTION = 0.08  # m: pairs closer than this enter the QP as constraints


@dataclass(frozen=True)
class ArmChain:
    """One arm as the multi-arm IK sees it (names in the IK model).

    Attributes:
        ee_site: the arm's end-effector site.
        joint_names: its joints, base to wrist.
        home_q: (n,) its home configuration [rad] (the posture target).
        velocity_limits: (n,) [rad/s].
        link_geoms: geoms kept above the table plane (links + rigid hand base).
        arm_geoms: the geoms kept clear of the other arms.
    """

    ee_site: str
    joint_names: tuple[str, ...]
    home_q: tuple[float, ...]
    velocity_limits: tuple[float, ...]
    link_geoms: tuple[int, ...]
    arm_geoms: tuple[int, ...]


class MultiArmIK:
    """mink IK of several arms in one QP on a private configuration of `model`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        arms: Sequence[ArmChain],
        table_plane: int,
        config: IKConfig | None = None,
        arm_clearance: float = ARM_CLEARANCE,
    ) -> None:
        self.model = model
        self.arms = tuple(arms)
        self.config = c = config or IKConfig()
        n_joints = sum(len(a.joint_names) for a in self.arms)
        if model.nv != n_joints:
            raise ValueError(
                f"the IK model must have only the arms' {n_joints} dofs, has {model.nv}; "
                "build it with arm_only_model()"
            )
        self.configuration = mink.Configuration(model)
        self.qpos_adr = [
            np.array([model.joint(j).qposadr[0] for j in a.joint_names]) for a in self.arms
        ]
        self.frame_tasks = [
            mink.FrameTask(
                a.ee_site,
                "site",
                position_cost=c.position_cost,
                orientation_cost=c.orientation_cost,
            )
            for a in self.arms
        ]
        self.posture_task = mink.PostureTask(model, cost=np.full(model.nv, c.posture_cost))
        self._home = np.zeros(model.nq)
        for a, adr in zip(self.arms, self.qpos_adr, strict=True):
            self._home[adr] = a.home_q
        self.posture_task.set_target(self._home)
        velocity = {
            j: v for a in self.arms for j, v in zip(a.joint_names, a.velocity_limits, strict=True)
        }
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, velocity),
            TablePlaneLimit(
                model,
                [g for a in self.arms for g in a.link_geoms],
                table_plane,
                margin=c.min_table_distance,
            ),
        ]
        self.arm_limit = mink.CollisionAvoidanceLimit(
            model,
            geom_pairs=[
                (list(a.arm_geoms), list(b.arm_geoms))
                for i, a in enumerate(self.arms)
                for b in self.arms[i + 1 :]
            ],
            minimum_distance_from_collisions=arm_clearance,
            collision_detection_distance=max(ARM_DETECTION, arm_clearance + 0.03),
        )
        self.limits.append(self.arm_limit)
        self.site_ids = [model.site(a.ee_site).id for a in self.arms]
        self._q = self._home.copy()

    # ------------------------------------------------------------------ state

    def reset(self, arm_qs: Sequence[NDArray]) -> None:
        """Start from one configuration (n_i,) [rad] per arm."""
        self._q = np.zeros(self.model.nq)
        for adr, q in zip(self.qpos_adr, arm_qs, strict=True):
            self._q[adr] = q

    @property
    def arm_qs(self) -> list[NDArray]:
        """The last commanded configuration of each arm."""
        return [self._q[adr].copy() for adr in self.qpos_adr]

    def fk(self, arm_qs: Sequence[NDArray]) -> list[tuple[NDArray, NDArray]]:
        """Each arm's ee site (position (3,), rotation (3, 3)) at the given configurations."""
        q = np.zeros(self.model.nq)
        for adr, aq in zip(self.qpos_adr, arm_qs, strict=True):
            q[adr] = aq
        self.configuration.update(q)
        return self._site_poses()

    def _site_poses(self) -> list[tuple[NDArray, NDArray]]:
        d = self.configuration.data
        return [(d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy()) for s in self.site_ids]

    def arm_distance(self) -> float:
        """The smallest distance [m] between two arms' collision geoms at the commanded q
        (negative: penetration); what the inter-arm limit keeps >= its clearance."""
        self.configuration.update(self._q)
        m, d = self.model, self.configuration.data
        best = np.inf
        fromto = np.zeros(6)
        for i, a in enumerate(self.arms):
            for b in self.arms[i + 1 :]:
                for g1 in a.arm_geoms:
                    for g2 in b.arm_geoms:
                        best = min(best, mujoco.mj_geomDistance(m, d, g1, g2, 1.0, fromto))
        return float(best)

    # ------------------------------------------------------------------ solve

    def solve(self, targets: Sequence[tuple[NDArray, NDArray]], dt: float) -> list[IKResult]:
        """One control step: move every arm's commanded q towards its ee target, jointly.

        Args:
            targets: one (position (3,) [m, world], rotation (3, 3)) per arm.
            dt: control period [s]; the velocity limits bound the motion within it.
        """
        if len(targets) != len(self.arms):
            raise ValueError(f"need one ee target per arm ({len(self.arms)}), got {len(targets)}")
        self.configuration.update(self._q)
        for task, (pos, rot) in zip(self.frame_tasks, targets, strict=True):
            task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot), pos))
        tasks = [*self.frame_tasks, self.posture_task]
        sub_dt = dt / self.config.iterations
        for _ in range(self.config.iterations):
            vel = mink.solve_ik(
                self.configuration,
                tasks,
                sub_dt,
                solver="daqp",
                damping=self.config.damping,
                limits=self.limits,
            )
            vel[~np.isfinite(vel)] = 0.0
            self.configuration.integrate_inplace(vel, sub_dt)
        self._q = self.configuration.q.copy()
        tol_p, tol_r = self.config.reach_tolerance
        out = []
        for (pos, rot), (p, r), adr in zip(targets, self._site_poses(), self.qpos_adr, strict=True):
            pos_err = float(np.linalg.norm(p - pos))
            rot_err = float(np.arccos(np.clip((np.trace(r.T @ rot) - 1.0) / 2.0, -1.0, 1.0)))
            out.append(
                IKResult(
                    arm_q=self._q[adr].copy(),
                    position_error=pos_err,
                    rotation_error=rot_err,
                    reachable=bool(pos_err <= tol_p and rot_err <= tol_r),
                )
            )
        return out

    def reachability(
        self, arm: int, position: NDArray, rotation: NDArray, dt: float, steps: int = 60
    ) -> float:
        """Residual pose error [m + 0.1 m/rad] of arm `arm` reaching the pose from home, the
        others holding home; state restored (as `ArmIK.reachability`)."""
        saved = self._q.copy()
        homes = [np.asarray(a.home_q, dtype=float) for a in self.arms]
        self.reset(homes)
        poses = self.fk(homes)
        poses[arm] = (np.asarray(position, float), np.asarray(rotation, float))
        res = None
        for _ in range(steps):
            res = self.solve(poses, dt)[arm]
        self._q = saved
        return res.position_error + 0.1 * res.rotation_error
