"""Hand retargeting, paper Eq. 1: human landmarks -> robot hand joint targets.

    q* = argmin_q  sum_i w_i || alpha * v_i - f_i(q) ||^2 + beta * || q - q_prev ||^2
         s.t. q_lo <= q <= q_hi

v_i are human key vectors (landmark b minus landmark a) expressed in the estimated hand frame and
rotated into the robot hand frame by the config's fixed `robot_R_human`; f_i(q) the matching robot
vectors (site B minus site A, or the site itself from the hand base) from forward kinematics and
analytic Jacobians (`kinematics.HandKinematics`); the terms come from the robot's config
(`config.RetargetConfig`, one YAML per robot hand). A "distance" match compares only lengths
(`alpha * |v_i| + offset` against `|f_i(q)|`), e.g. the thumb-index distance for a gripper.

The solver is a bounded Levenberg-Marquardt (Gauss-Newton with damping on the free set of an
active-set projection), warm-started from the previous solution (whose kinematics it reuses)
and from the previous frame's final damping. A config's `restarts` also start it, now and then,
from given joint values (a second basin). Non-convergence is counted in `stats` and flagged in
`last_converged`; the best iterate found is returned, never a stale one. Per frame it costs
~0.1-0.3 ms on the hand video (Shadow to Allegro, 2-core CPU; benchmarks/README.md): at these
sizes the count of numpy calls, ~1-2 us each, sets the time, which is why the hot path avoids
small reductions and gathers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dposv as _lapack_dposv

from oat_teleop.retarget.config import BASE, RetargetConfig, VectorMatch
from oat_teleop.retarget.kinematics import HandKinematics
from oat_teleop.types import Handedness, all_finite

_MIRROR_Y = np.array([1.0, -1.0, 1.0])
#: a restart's fit must be below this fraction of the warm start's to replace it (hysteresis)
RESTART_GAIN = 0.5
#: the largest LM damping a frame's solve starts from (the last frame's final damping, carried
#: over: starting each frame from `config.damping` cost ~4 rejected trial steps per frame)
LAM_WARM_MAX = 1e-2


def _dposv(a: NDArray, b: NDArray, overwrite: bool = True) -> tuple[NDArray, int]:
    """Solve the SPD system a x = b with LAPACK's Cholesky (less call overhead than numpy);
    `a` is overwritten unless `overwrite` is False."""
    _, x, info = _lapack_dposv(a, b, lower=0, overwrite_a=int(overwrite), overwrite_b=0)
    return x, int(info)


def _any(mask: NDArray) -> bool:
    """mask.any() for a small boolean vector, ~5x cheaper (the method's dispatch costs ~2 us,
    more than the solver's arithmetic at this size)."""
    return True in mask.tolist()


@dataclass
class RetargetStats:
    """Counters over the solves since `reset()`."""

    calls: int = 0
    failures: int = 0  # solves that did not converge within max_iterations or went non-finite
    iterations: int = 0
    last_iterations: int = 0
    last_cost: float = 0.0
    last_converged: bool = True
    last_reason: str = ""
    history: list[str] = field(default_factory=list)  # reasons of the last few failures
    restarts_won: int = 0  # solves whose result came from a config restart, not the warm start


class HandRetargeter:
    """Eq. 1 for one robot hand.

    Args:
        model: hand-only MjModel (base at the world origin, world = robot hand frame), hinge or
            slide joints only, one per hand action.
        config: which sites match which landmarks, alpha, beta, robot_R_human.
        ctrl_from_q: optional linear q -> ctrl map of the robot; without it the call returns q.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: RetargetConfig,
        ctrl_from_q: Callable[[NDArray], NDArray] | None = None,
    ) -> None:
        HandKinematics.check_model(model)
        site_names = [model.site(i).name for i in range(model.nsite)]
        used: list[VectorMatch] = []
        for v in config.vectors:
            missing = [s for s in v.robot if s != BASE and s not in site_names]
            if missing:
                if v.optional:
                    continue
                raise ValueError(
                    f"config {config.name!r} names sites {missing} that the model lacks; "
                    f"available sites: {site_names}"
                )
            used.append(v)
        if not used:
            raise ValueError(f"no match of config {config.name!r} fits the model's sites")
        self.matches: tuple[VectorMatch, ...] = tuple(used)
        sites = sorted({s for v in used for s in v.robot if s != BASE})
        kin = HandKinematics(model, sites)
        self.kinematics = kin
        self.model = model
        self.config = config
        self.ctrl_from_q = ctrl_from_q
        self.nq = kin.nq
        self.lower, self.upper = kin.lower, kin.upper
        self._site_ids = kin.site_ids
        self._site_index = kin.site_index
        ns = len(sites)
        # bound methods, looked up once: the solve loop calls them a few times per iteration
        self._fk = kin.fk
        self._kinematics = kin.kinematics
        self._axis_major_jacobian = kin.axis_major_jacobian
        self.site_positions = kin.site_positions
        self.site_jacobians = kin.site_jacobians
        # index arrays for vector / distance terms: site slot of A (or -1 for base) and B
        vec = [v for v in used if v.kind == "vector"]
        dist = [v for v in used if v.kind == "distance"]
        self._vec_a = np.array([self._slot(v.robot[0]) for v in vec], dtype=int)
        self._vec_b = np.array([self._slot(v.robot[1]) for v in vec], dtype=int)
        self._vec_h = np.array([v.human for v in vec], dtype=int).reshape(-1, 2)
        self._vec_w = np.array([v.weight for v in vec])
        a0 = config.alpha
        self._vec_alpha = np.array([a0 if v.alpha is None else v.alpha for v in vec])[:, None]
        self._dist_a = np.array([self._slot(v.robot[0]) for v in dist], dtype=int)
        self._dist_b = np.array([self._slot(v.robot[1]) for v in dist], dtype=int)
        self._dist_h = np.array([v.human for v in dist], dtype=int).reshape(-1, 2)
        self._dist_w = np.array([v.weight for v in dist])
        self._dist_off = np.array([v.offset for v in dist])
        self._dist_alpha = np.array([a0 if v.alpha is None else v.alpha for v in dist])
        self._rrh = np.asarray(config.robot_R_human)
        # Constant selection matrices: robot vectors are linear in the stacked site positions.
        nvec, ndist = len(vec), len(dist)

        def select(a: NDArray, b: NDArray, w: NDArray) -> NDArray:
            out = np.zeros((3 * len(a), 3 * ns))
            for r, (ia, ib, wr) in enumerate(zip(a, b, np.sqrt(w), strict=True)):
                out[3 * r : 3 * r + 3, 3 * ib : 3 * ib + 3] += wr * np.eye(3)
                if ia >= 0:
                    out[3 * r : 3 * r + 3, 3 * ia : 3 * ia + 3] -= wr * np.eye(3)
            return out

        def axis_major(sel: NDArray) -> NDArray:
            """The same map for positions stacked axis-major (x of all sites, then y, z)."""
            perm = (3 * np.arange(ns)[None, :] + np.arange(3)[:, None]).reshape(-1)
            return sel[:, perm]

        self._sel_v = select(self._vec_a, self._vec_b, self._vec_w)  # (3V, 3S), sqrt-weighted
        self._sel_d = select(self._dist_a, self._dist_b, np.ones(ndist))  # (3D, 3S)
        self._sel_v_ax = axis_major(self._sel_v)

        # ... and the linear map from (21, 3) robot-axis landmarks to the targets
        def diff(h: NDArray, scale: NDArray) -> NDArray:
            out = np.zeros((len(h), 21))
            for r, (ha, hb) in enumerate(h):
                out[r, hb] += scale[r]
                out[r, ha] -= scale[r]
            return out

        self._tv_map = diff(self._vec_h, self._vec_alpha[:, 0] * np.sqrt(self._vec_w))  # (V, 21)
        self._td_map = diff(self._dist_h, np.ones(ndist))  # (D, 21)
        self._sqrt_wv = np.repeat(np.sqrt(self._vec_w), 3)  # (3V,)
        self._sqrt_wd = np.sqrt(self._dist_w)  # (D,)
        self._nvec3, self._ndist = 3 * nvec, ndist
        self._ones3 = np.ones(3)
        # the selection rows of the whole Jacobian: vector rows fixed, distance rows
        # written per evaluation at these flat positions (axis-major columns i * S + site)
        self._jac_rows = np.zeros((3 * nvec + ndist, 3 * ns))
        self._jac_rows[: 3 * nvec] = self._sel_v_ax
        rows_d = 3 * nvec + np.repeat(np.arange(ndist), 3)
        ax = np.tile(np.arange(3), ndist)
        self._dist_b_flat = rows_d * 3 * ns + ax * ns + np.repeat(self._dist_b, 3)
        self._dist_a_has = np.repeat(self._dist_a >= 0, 3)
        self._dist_a_flat = (rows_d * 3 * ns + ax * ns + np.repeat(self._dist_a, 3))[
            self._dist_a_has
        ]
        self._no_dist = np.zeros((0, 3))
        self._no_vec = np.zeros(0)
        self._clipped = False  # the last step left a joint on a limit
        q0 = np.clip(model.qpos0.copy(), self.lower, self.upper)
        self._q_init = q0
        self._restarts = self._restart_indices(model, config)
        self.reset()

    def _restart_indices(
        self, model: mujoco.MjModel, config: RetargetConfig
    ) -> tuple[tuple[NDArray, NDArray], ...]:
        """The config's restarts as (q indices, values), checked against the model's joints."""
        joints = [model.joint(j).name for j in range(model.njnt)]
        out = []
        for r in config.restarts:
            idx, val = [], []
            for name, value in r:
                if name not in joints:
                    raise ValueError(
                        f"config {config.name!r}: restart joint {name!r} is not in the hand "
                        f"model; its joints: {joints}"
                    )
                j = int(model.jnt_qposadr[joints.index(name)])
                if not self.lower[j] <= value <= self.upper[j]:
                    raise ValueError(
                        f"config {config.name!r}: restart {name}={value} is outside the joint's "
                        f"range [{self.lower[j]:.3f}, {self.upper[j]:.3f}]"
                    )
                idx.append(j)
                val.append(value)
            out.append((np.array(idx, dtype=np.intp), np.array(val)))
        return tuple(out)

    def _slot(self, site: str) -> int:
        return -1 if site == BASE else self._site_index[site]

    def reset(self, q: NDArray | None = None) -> None:
        """Restart the warm start from `q` (default: qpos0 within the limits) and the stats."""
        self.q = (
            self._q_init.copy()
            if q is None
            else np.clip(np.asarray(q, float), self.lower, self.upper)
        )
        self.q.flags.writeable = False  # read-only: the cached kinematics are keyed by it
        self.stats = RetargetStats()
        self._since_restart = self.config.restart_every  # restart on the first frame
        self._lam = self.config.damping  # the LM damping to start from, carried over frames

    def targets(self, landmarks_hand: NDArray) -> tuple[NDArray, NDArray]:
        """Robot-frame targets: (V, 3) alpha * vectors and (D,) target lengths [m] from (21, 3)
        landmarks in the human palm frame."""
        tv_w, td = self._targets_w(np.asarray(landmarks_hand, dtype=np.float64) @ self._rrh.T)
        return (tv_w / self._sqrt_wv).reshape(-1, 3), td

    def _targets_w(self, lv: NDArray) -> tuple[NDArray, NDArray]:
        """`targets` for (21, 3) landmarks already in robot axes, as the solver uses them:
        the sqrt-weighted flattened vector targets (3V,) and the target lengths (D,)."""
        tv_w = (self._tv_map @ lv).reshape(-1) if self._nvec3 else self._no_vec
        if not self._ndist:
            return tv_w, self._dist_off
        dv = self._td_map @ lv
        td = self._dist_alpha * np.sqrt((dv * dv).sum(axis=1)) + self._dist_off
        return tv_w, np.maximum(td, 0.0)

    def _errors(self, pos: NDArray, tv_w: NDArray, td: NDArray) -> tuple[NDArray, NDArray]:
        """Weighted residual e (R,) at site positions pos (S, 3), and the distance terms'
        sqrt-weighted unit difference vectors (D, 3) (for their Jacobian)."""
        pflat = pos.reshape(-1)
        if not self._ndist:
            return self._sel_v @ pflat - tv_w, self._no_dist
        dvec = (self._sel_d @ pflat).reshape(-1, 3)
        dn = np.sqrt((dvec * dvec) @ self._ones3)
        u = dvec * (self._sqrt_wd / np.maximum(dn, 1e-9))[:, None]
        e_d = (dn - td) * self._sqrt_wd
        if not self._nvec3:
            return e_d, u
        return np.concatenate((self._sel_v @ pflat - tv_w, e_d)), u

    def _jacobian(self, jt: NDArray, u: NDArray) -> NDArray:
        """(R, nv) Jacobian of `_errors` from the site Jacobian jt (3S axis-major, nv): one
        matmul with the selection rows, whose distance rows are u_d^T (site B - site A)."""
        if self._ndist:
            w = self._jac_rows  # reused buffer: only the distance entries change
            uf = u.reshape(-1)
            w.flat[self._dist_b_flat] = uf
            if self._dist_a_flat.size:
                w.flat[self._dist_a_flat] = -uf[self._dist_a_has]
            return w @ jt
        return self._sel_v_ax @ jt

    def _residual(self, q: NDArray, tv_w: NDArray, td: NDArray) -> tuple[NDArray, NDArray]:
        """Weighted residual e (R,) and its Jacobian (R, nv) at q; tv_w are the sqrt-weighted
        flattened vector targets (3V,), td the target lengths (D,)."""
        pos = self._fk(np.asarray(q, dtype=np.float64))  # not cached: for references, tests
        jt = self._axis_major_jacobian(pos)
        e, dvec = self._errors(pos, tv_w, td)
        return e, self._jacobian(jt, dvec)

    # ------------------------------------------------------------------ Eq. 1
    def solve(
        self, landmarks_hand: NDArray, q_prev: NDArray | None = None
    ) -> tuple[NDArray, bool, int, float]:
        """Minimise Eq. 1 for (21, 3) landmarks [m] in the human palm frame, warm-started and
        regularised at q_prev (default: the last solution). Returns (q, converged, iterations,
        cost). Tries the config's restarts too. Does not update the warm start."""
        lh = np.asarray(landmarks_hand, dtype=np.float64)
        if lh.shape != (21, 3):
            raise ValueError(f"landmarks must have shape (21, 3), got {lh.shape}")
        if not all_finite(lh):
            raise ValueError("landmarks contain NaN or inf; drop the frame")
        qp = self.q if q_prev is None else np.array(q_prev, dtype=np.float64)
        return self._solve(lh @ self._rrh.T, qp, restart=True)[:4]

    def _solve(
        self, lv: NDArray, qp: NDArray, restart: bool = False, lam0: float | None = None
    ) -> tuple[NDArray, bool, int, float, float]:
        """`solve` for validated (21, 3) landmarks in robot axes: from the warm start qp (and
        damping lam0), and, with `restart`, also from each of the config's restarts (qp with
        some joints set). Returns (q, converged, iterations, cost, the warm start's final
        damping).

        A restart replaces the warm start's solution when its fit (Eq. 1 without the
        smoothness term) is below RESTART_GAIN times the warm start's: the smoothness term
        would keep a wrong basin for ever (leaving it costs beta |jump|^2 in every frame's
        comparison), and the factor is the hysteresis that stops two similar basins from
        alternating. The iterations reported are those of all starts together."""
        tv_w, td = self._targets_w(lv)
        *best, lam = self._descend(tv_w, td, qp, qp, lam0)
        if not (restart and self._restarts):
            return (*best, lam)
        beta = self.config.beta

        def fit(q: NDArray, cost: float) -> float:
            dq = q - qp
            return cost - beta * float(dq @ dq)

        iterations = best[2]
        best_fit = fit(best[0], best[3])
        for idx, val in self._restarts:
            q0 = qp.copy()
            q0[idx] = val
            q0.flags.writeable = False
            *trial, _ = self._descend(tv_w, td, qp, q0)
            iterations += trial[2]
            trial_fit = fit(trial[0], trial[3])
            if trial_fit < RESTART_GAIN * best_fit:
                best, best_fit = trial, trial_fit
                self.stats.restarts_won += 1
        return best[0], best[1], iterations, best[3], lam

    def _descend(
        self, tv_w: NDArray, td: NDArray, qp: NDArray, q0: NDArray, lam0: float | None = None
    ) -> tuple[NDArray, bool, int, float, float]:
        """One bounded Levenberg-Marquardt descent of Eq. 1 from q0 (damping lam0, default
        `config.damping`), regularised at qp, for the targets of `_targets_w`. Returns (q,
        converged, iterations, cost, the final damping).

        Written for small problems (2-20 joints), where each numpy call's overhead (~1 us)
        costs more than its arithmetic: the kinematics at the warm start come from the last
        solve, a rejected trial step costs forward kinematics only (no Jacobian), and the
        active-set bookkeeping runs only while a joint sits on a limit."""
        cfg = self.config
        beta, tol, ctol = cfg.beta, cfg.tolerance, cfg.cost_tolerance
        lo, hi = self.lower, self.upper
        diag = slice(None, None, self.nq + 1)
        q = q0
        pos, jt = self._kinematics(q)
        e, dvec = self._errors(pos, tv_w, td)
        jac = self._jacobian(jt, dvec)
        cost = float(e @ e)
        d = None  # q - qp, None while zero
        if q0 is not qp:
            d = q0 - qp
            cost += beta * float(d @ d)
        on_limit = _any((q <= lo) | (q >= hi))
        lam = cfg.damping if lam0 is None else lam0
        converged = False
        it = 0
        for it in range(1, cfg.max_iterations + 1):  # noqa: B007 - reported below
            g = jac.T @ e  # (nv,) half-gradient
            if d is not None:
                g += beta * d
            h = jac.T @ jac  # (nv, nv) Gauss-Newton Hessian
            h.flat[diag] += beta
            free = None
            if on_limit:  # the active set: joints on a limit that the gradient pushes out
                blocked = np.where(g > 0, q <= lo, q >= hi)
                if _any(blocked):
                    free = ~blocked
                    if not _any(free):
                        converged = True
                        break
            hd = h.diagonal()  # LM scales the damping by the curvature
            small = False
            while lam < 1e10:
                step = self._bounded_step(h, lam * hd + 1e-12, g, q, free)
                if step is None:
                    lam = max(lam * 10.0, 1e-9)
                    continue
                moved = max(map(abs, step.tolist()))
                if moved < tol and lam <= 1e-2:
                    # the (nearly undamped) Gauss-Newton step from q is below the tolerance:
                    # q is the solution, no need to evaluate q + step
                    small = True
                    break
                q_new = q + step
                pos = self._fk(q_new)
                e_new, dvec = self._errors(pos, tv_w, td)
                d_new = q_new - qp
                cost_new = float(e_new @ e_new) + beta * float(d_new @ d_new)
                if cost_new <= cost:
                    break
                lam = max(lam * 10.0, 1e-9)
            else:
                converged = True  # no descent direction left: a (bounded) stationary point
                break
            if small:
                converged = True
                break
            _, jt = self._kinematics(q_new, pos)
            jac = self._jacobian(jt, dvec)
            decrease = cost - cost_new
            q, e, cost, d = q_new, e_new, cost_new, d_new
            on_limit = self._clipped
            lam *= 0.1
            if moved < tol or decrease <= ctol * cost + 1e-16:
                converged = True
                break
        return q, converged, it, cost, lam

    def _bounded_step(
        self, h: NDArray, damp: NDArray, g: NDArray, q: NDArray, free: NDArray | None
    ) -> NDArray | None:
        """The damped Newton step dq of (h + diag(damp)) dq = -g on the free joints (all when
        `free` is None) that keeps q + dq within the limits: joints the step would push past a
        limit are pinned at it and the rest re-solved (up to 4 times). None when the system is
        not positive definite. Sets `_clipped` when a joint ends on a limit.

        Pinned joints are eliminated by masking (their rows and columns replaced by the
        identity, their moves moved to the right-hand side) rather than by gathering a reduced
        system: the same solution with fewer, cheaper numpy calls."""
        lo, hi = self.lower, self.upper
        a = h.copy()
        a.flat[:: self.nq + 1] += damp
        if free is None:  # the common case: one solve, and done when it stays in bounds
            step, info = _dposv(a, -g, overwrite=False)
            if info != 0:
                return None
            q_try = q + step
            pinned = (q_try < lo) | (q_try > hi)
            if not _any(pinned):
                self._clipped = False
                return step
            delta = np.where(pinned, np.minimum(np.maximum(q_try, lo), hi) - q, 0.0)
            moves = True
        else:
            pinned = ~free  # the active set is fixed and does not move
            delta = np.zeros(self.nq)
            moves = False
        self._clipped = True
        step = delta
        for _ in range(4):
            if False not in pinned.tolist():
                return delta
            keep = (~pinned).astype(np.float64)
            a_free = a * (keep[:, None] * keep)
            a_free.flat[:: self.nq + 1] += 1.0 - keep  # pinned rows/columns: the identity
            # free rows see the pinned joints' moves through the coupling a_fp delta_p
            rhs = np.where(pinned, delta, -(g + a @ delta)) if moves else -g * keep
            moves = True
            step, info = _dposv(a_free, rhs)
            if info != 0:
                return None
            q_try = q + step
            over = (q_try < lo) | (q_try > hi)
            if not _any(over):
                return step
            delta = np.where(over, np.minimum(np.maximum(q_try, lo), hi) - q, delta)
            pinned = pinned | over
        return np.minimum(np.maximum(q + step, lo), hi) - q

    def retarget(
        self, landmarks_3d: NDArray, hand_rotation: NDArray, handedness: Handedness = "right"
    ) -> NDArray:
        """Hand targets for one frame: (21, 3) wrist-relative landmarks [m] in camera axes and
        camera_R_hand (3, 3) (the estimated palm frame) -> ctrl (n,) (or q when no map).

        A left hand is mirrored (palm-frame y -> -y) into the right hand the config maps."""
        r = np.asarray(hand_rotation, dtype=np.float64)
        lm = np.asarray(landmarks_3d, dtype=np.float64)
        if r.shape != (3, 3) or not all_finite(r):
            raise ValueError(f"hand_rotation must be a finite (3, 3) rotation, got {r.shape}")
        if lm.shape != (21, 3):
            raise ValueError(f"landmarks_3d must have shape (21, 3), got {lm.shape}")
        if not all_finite(lm):
            raise ValueError("landmarks_3d contain NaN or inf; drop the frame")
        if handedness == "right":
            to_robot = r @ self._rrh.T  # landmarks -> palm frame (R^T l) -> robot axes
        elif handedness == "left":
            to_robot = (r * _MIRROR_Y) @ self._rrh.T
        else:
            raise ValueError(f"handedness must be 'left' or 'right', got {handedness!r}")
        restart = self._since_restart >= self.config.restart_every
        self._since_restart = 1 if restart else self._since_restart + 1
        q, converged, it, cost, lam = self._solve(lm @ to_robot, self.q, restart, self._lam)
        self._lam = min(max(lam, self.config.damping), LAM_WARM_MAX)
        st = self.stats
        st.calls += 1
        st.iterations += it
        st.last_iterations = it
        st.last_cost = cost
        st.last_converged = converged
        if not all_finite(q):
            st.failures += 1
            st.last_converged = False
            st.last_reason = "non-finite solution; kept the previous q"
            st.history = (st.history + [st.last_reason])[-10:]
            q = self.q
        else:
            if not converged:
                st.failures += 1
                st.last_reason = f"not converged in {it} iterations (cost {cost:.3g})"
                st.history = (st.history + [st.last_reason])[-10:]
            q.flags.writeable = False  # the cached kinematics are keyed by this array
            self.q = q
        return self.ctrl(q)

    def ctrl(self, q: NDArray) -> NDArray:
        """The robot's hand actuator targets for joint positions q (identity without a map)."""
        if self.ctrl_from_q is None:
            return np.array(q, dtype=np.float64)
        return np.asarray(self.ctrl_from_q(np.asarray(q)), dtype=np.float64)

    def settings(self) -> dict:
        return {"config": self.config.to_dict(), "matches_used": len(self.matches)}
