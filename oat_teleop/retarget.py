"""Hand retargeting, paper Eq. 1: human landmarks -> robot hand joint targets.

    q* = argmin_q  sum_i w_i || alpha * v_i - f_i(q) ||^2 + beta * || q - q_prev ||^2
         s.t. q_lo <= q <= q_hi

v_i are human key vectors (landmark b minus landmark a) expressed in the estimated hand frame and
rotated into the robot hand frame by the config's fixed `robot_R_human`; f_i(q) the matching robot
vectors (site B minus site A, or the site itself from the hand base) from MuJoCo forward
kinematics, with analytic Jacobians from `mj_jacSite`. A "distance" match compares only lengths
(`alpha * |v_i| + offset` against `|f_i(q)|`), e.g. the thumb-index distance for a gripper.

The solver is a bounded Levenberg-Marquardt (Gauss-Newton with damping on the free set of an
active-set projection), warm-started from the previous solution. Non-convergence is counted in
`stats` and flagged in `last_converged`; the best iterate found is returned, never a stale one.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
import yaml
from numpy.typing import NDArray
from scipy.linalg.lapack import dposv as _lapack_dposv

from oat_teleop.types import Handedness

MatchKind = Literal["vector", "distance"]


def _dposv(a: NDArray, b: NDArray) -> tuple[NDArray, int]:
    """Solve the SPD system a x = b with LAPACK's Cholesky (less call overhead than numpy)."""
    _, x, info = _lapack_dposv(a, b, lower=0, overwrite_a=1, overwrite_b=0)
    return x, int(info)


_MIRROR_Y = np.array([1.0, -1.0, 1.0])
BASE = "base"  # the robot hand base (world origin) as the start of a robot vector

#: robot frame (+x out of the palm, +z to the fingertips) from the human palm frame
#: (+x to the middle MCP, +z out of the palm): robot x = human z, robot z = human x, y = -y.
DEFAULT_ROBOT_R_HUMAN = ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0))


@dataclass(frozen=True)
class VectorMatch:
    """One term of Eq. 1: human landmarks (a -> b) against robot sites (A -> B).

    `robot[0]` may be "base" (the hand base at the origin). `alpha` overrides the config's
    scale for this match (e.g. a robot whose pinch spans twice a human's). `offset` [m] is added
    to the scaled human length of a "distance" match. `optional` matches are dropped when a site
    is missing.
    """

    human: tuple[int, int]
    robot: tuple[str, str]
    kind: MatchKind = "vector"
    weight: float = 1.0
    offset: float = 0.0
    optional: bool = False
    alpha: float | None = None

    def __post_init__(self) -> None:
        if len(self.human) != 2 or not all(0 <= int(i) < 21 for i in self.human):
            raise ValueError(f"human must be two MediaPipe indices in [0, 20], got {self.human}")
        if len(self.robot) != 2:
            raise ValueError(f"robot must be two site names (or 'base', site), got {self.robot}")
        if self.kind not in ("vector", "distance"):
            raise ValueError(f"kind must be 'vector' or 'distance', got {self.kind!r}")
        if not self.weight > 0:
            raise ValueError(f"weight must be positive, got {self.weight}")
        object.__setattr__(self, "human", (int(self.human[0]), int(self.human[1])))
        object.__setattr__(self, "robot", (str(self.robot[0]), str(self.robot[1])))


@dataclass(frozen=True)
class RetargetConfig:
    """Per end effector mapping data (one YAML file each, see `retarget_configs/`).

    alpha: human->robot size scale; beta [m^2/rad^2 or m^2/m^2]: smoothness weight;
    robot_R_human (3, 3): robot hand frame from the human palm frame (of a right hand; left
    hands are mirrored to right ones first). The solve stops when no joint moves more than
    `tolerance` or the cost falls by less than `cost_tolerance` (relative) in an iteration.
    """

    name: str
    vectors: tuple[VectorMatch, ...]
    alpha: float = 1.0
    beta: float = 1.0e-4
    robot_R_human: tuple[tuple[float, ...], ...] = DEFAULT_ROBOT_R_HUMAN
    max_iterations: int = 30
    tolerance: float = 1e-4
    cost_tolerance: float = 1e-4
    damping: float = 1e-6
    description: str = ""

    def __post_init__(self) -> None:
        if not self.vectors:
            raise ValueError(f"config {self.name!r} has no vectors to match")
        if not (self.alpha > 0 and self.beta >= 0 and self.max_iterations >= 1):
            raise ValueError(
                f"need alpha > 0, beta >= 0, max_iterations >= 1; got {self.alpha}, {self.beta}, "
                f"{self.max_iterations}"
            )
        r = np.asarray(self.robot_R_human, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
            raise ValueError(f"robot_R_human must be a 3x3 rotation, got {r.tolist()}")
        if np.linalg.det(r) < 0:
            raise ValueError("robot_R_human must have det +1 (a rotation, not a reflection)")
        object.__setattr__(self, "robot_R_human", tuple(tuple(row) for row in r.tolist()))

    @classmethod
    def from_dict(cls, d: dict) -> RetargetConfig:
        d = dict(d)
        vectors = tuple(
            VectorMatch(
                human=tuple(v["human"]),
                robot=tuple(v["robot"]),
                kind=v.get("kind", "vector"),
                weight=float(v.get("weight", 1.0)),
                offset=float(v.get("offset", 0.0)),
                optional=bool(v.get("optional", False)),
                alpha=None if v.get("alpha") is None else float(v["alpha"]),
            )
            for v in d.pop("vectors")
        )
        known = {
            "name",
            "alpha",
            "beta",
            "robot_R_human",
            "max_iterations",
            "tolerance",
            "cost_tolerance",
            "damping",
            "description",
        }
        unknown = set(d) - known
        if unknown:
            raise ValueError(
                f"unknown retarget config keys {sorted(unknown)}; valid: {sorted(known)}"
            )
        for key in ("alpha", "beta", "tolerance", "cost_tolerance", "damping"):
            if key in d:
                d[key] = float(d[key])
        return cls(vectors=vectors, **d)

    @classmethod
    def from_yaml(cls, path: str | Path) -> RetargetConfig:
        with open(path) as f:
            return cls.from_dict(yaml.safe_load(f))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "alpha": self.alpha,
            "beta": self.beta,
            "robot_R_human": [list(r) for r in self.robot_R_human],
            "max_iterations": self.max_iterations,
            "tolerance": self.tolerance,
            "cost_tolerance": self.cost_tolerance,
            "damping": self.damping,
            "vectors": [
                {
                    "human": list(v.human),
                    "robot": list(v.robot),
                    "kind": v.kind,
                    "weight": v.weight,
                    "offset": v.offset,
                    "optional": v.optional,
                }
                for v in self.vectors
            ],
        }


CONFIG_NAMES = ("parallel_gripper", "three_finger", "five_finger")


def load_config(name: str) -> RetargetConfig:
    """A shipped config by end-effector name (one of CONFIG_NAMES)."""
    if name not in CONFIG_NAMES:
        raise ValueError(f"unknown retarget config {name!r}; shipped: {list(CONFIG_NAMES)}")
    res = importlib.resources.files("oat_teleop") / "retarget_configs" / f"{name}.yaml"
    return RetargetConfig.from_dict(yaml.safe_load(res.read_text()))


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
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        if model.nq != model.nv or np.any(
            (model.jnt_type != mujoco.mjtJoint.mjJNT_HINGE)
            & (model.jnt_type != mujoco.mjtJoint.mjJNT_SLIDE)
        ):
            raise ValueError("the hand model must have hinge/slide joints only (nq == nv)")
        self.model = model
        self.data = mujoco.MjData(model)
        self.config = config
        self.ctrl_from_q = ctrl_from_q
        n = model.nq
        self.nq = n
        limited = model.jnt_limited.astype(bool)
        self.lower = np.where(limited, model.jnt_range[:, 0], -np.inf)
        self.upper = np.where(limited, model.jnt_range[:, 1], np.inf)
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
        self._site_ids = [site_names.index(s) for s in sites]
        self._site_index = {s: k for k, s in enumerate(sites)}
        self._jac = np.zeros((len(sites), 3, model.nv))  # (S, 3, nv)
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
        ns = len(sites)
        nvec, ndist = len(vec), len(dist)

        def select(a: NDArray, b: NDArray, w: NDArray) -> NDArray:
            out = np.zeros((3 * len(a), 3 * ns))
            for r, (ia, ib, wr) in enumerate(zip(a, b, np.sqrt(w), strict=True)):
                out[3 * r : 3 * r + 3, 3 * ib : 3 * ib + 3] += wr * np.eye(3)
                if ia >= 0:
                    out[3 * r : 3 * r + 3, 3 * ia : 3 * ia + 3] -= wr * np.eye(3)
            return out

        self._sel_v = select(self._vec_a, self._vec_b, self._vec_w)  # (3V, 3S), sqrt-weighted
        self._sel_d = select(self._dist_a, self._dist_b, np.ones(ndist))  # (3D, 3S)
        self._sqrt_wv = np.repeat(np.sqrt(self._vec_w), 3)  # (3V,)
        self._sqrt_wd = np.sqrt(self._dist_w)  # (D,)
        self._nvec3, self._ndist = 3 * nvec, ndist
        self._jac_flat = self._jac.reshape(3 * ns, model.nv)  # view
        self._diag = np.arange(model.nv)
        q0 = np.clip(model.qpos0.copy(), self.lower, self.upper)
        self._q_init = q0
        self.reset()

    def _slot(self, site: str) -> int:
        return -1 if site == BASE else self._site_index[site]

    def reset(self, q: NDArray | None = None) -> None:
        """Restart the warm start from `q` (default: qpos0 within the limits) and the stats."""
        self.q = (
            self._q_init.copy()
            if q is None
            else np.clip(np.asarray(q, float), self.lower, self.upper)
        )
        self.stats = RetargetStats()

    # ------------------------------------------------------------------ kinematics
    def site_positions(self, q: NDArray) -> dict[str, NDArray]:
        """{site: (3,) position [m] in the hand frame} for the matched sites at q."""
        pos = self._fk(np.asarray(q, dtype=np.float64), jac=False)
        return {s: pos[k].copy() for s, k in self._site_index.items()}

    def _fk(self, q: NDArray, jac: bool = True) -> NDArray:
        """(S, 3) matched site positions; fills self._jac (S, 3, nv) when jac."""
        m, d = self.model, self.data
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        if jac:
            mujoco.mj_comPos(m, d)
            for k, sid in enumerate(self._site_ids):
                mujoco.mj_jacSite(m, d, self._jac[k], None, sid)
        return d.site_xpos[self._site_ids]

    def targets(self, landmarks_hand: NDArray) -> tuple[NDArray, NDArray]:
        """Robot-frame targets: (V, 3) alpha * vectors and (D,) target lengths [m] from (21, 3)
        landmarks in the human palm frame."""
        lv = landmarks_hand @ self._rrh.T  # (21, 3) in robot axes
        tv = self._vec_alpha * (lv[self._vec_h[:, 1]] - lv[self._vec_h[:, 0]])
        dv = lv[self._dist_h[:, 1]] - lv[self._dist_h[:, 0]]
        td = self._dist_alpha * np.sqrt((dv * dv).sum(axis=1)) + self._dist_off
        return tv, np.maximum(td, 0.0)

    def _residual(self, q: NDArray, tv_w: NDArray, td: NDArray) -> tuple[NDArray, NDArray]:
        """Weighted residual e (R,) and its Jacobian (R, nv) at q; tv_w are the sqrt-weighted
        flattened vector targets (3V,), td the target lengths (D,)."""
        pos = self._fk(q, True).reshape(-1)  # (3S,)
        nv3 = self._nvec3
        e = np.empty(nv3 + self._ndist)
        jac = np.empty((nv3 + self._ndist, self.nq))
        e[:nv3] = self._sel_v @ pos - tv_w
        jac[:nv3] = self._sel_v @ self._jac_flat
        if self._ndist:
            dvec = (self._sel_d @ pos).reshape(-1, 3)  # (D, 3)
            dn = np.sqrt((dvec * dvec).sum(axis=1))
            u = dvec / np.maximum(dn, 1e-9)[:, None]
            bd = (self._sel_d @ self._jac_flat).reshape(-1, 3, self.nq)  # (D, 3, nv)
            e[nv3:] = (dn - td) * self._sqrt_wd
            jac[nv3:] = (u[:, :, None] * bd).sum(axis=1) * self._sqrt_wd[:, None]
        return e, jac

    # ------------------------------------------------------------------ Eq. 1
    def solve(
        self, landmarks_hand: NDArray, q_prev: NDArray | None = None
    ) -> tuple[NDArray, bool, int, float]:
        """Minimise Eq. 1 for (21, 3) landmarks [m] in the human palm frame, warm-started and
        regularised at q_prev (default: the last solution). Returns (q, converged, iterations,
        cost). Does not update the warm start."""
        lh = np.asarray(landmarks_hand, dtype=np.float64)
        if lh.shape != (21, 3):
            raise ValueError(f"landmarks must have shape (21, 3), got {lh.shape}")
        if not np.all(np.isfinite(lh)):
            raise ValueError("landmarks contain NaN or inf; drop the frame")
        qp = self.q if q_prev is None else np.asarray(q_prev, dtype=np.float64)
        tv, td = self.targets(lh)
        tv_w = tv.reshape(-1) * self._sqrt_wv
        cfg = self.config
        beta = cfg.beta
        lo, hi = self.lower, self.upper
        q = qp.copy()
        e, jac = self._residual(q, tv_w, td)
        cost = float(e @ e)  # + beta * |q - qp|^2, zero at the start
        lam = cfg.damping
        converged = False
        it = 0
        for it in range(1, cfg.max_iterations + 1):  # noqa: B007 - reported below
            dq_prev = q - qp
            g = jac.T @ e + beta * dq_prev  # (nv,) half-gradient
            h = jac.T @ jac  # (nv, nv) Gauss-Newton Hessian
            h.flat[:: self.nq + 1] += beta
            free = ~(((q <= lo) & (g > 0)) | ((q >= hi) & (g < 0)))
            all_free = bool(free.all())
            if not all_free and not free.any():
                converged = True
                break
            hd = h.diagonal().copy()
            accepted = False
            while lam < 1e10:
                q_new, ok = self._bounded_step(h, hd, g, q, free, all_free, lam)
                if not ok:
                    lam = max(lam * 10.0, 1e-9)
                    continue
                e_new, jac_new = self._residual(q_new, tv_w, td)
                d_new = q_new - qp
                cost_new = float(e_new @ e_new) + beta * float(d_new @ d_new)
                if cost_new <= cost:
                    accepted = True
                    break
                lam = max(lam * 10.0, 1e-9)
            if not accepted:
                converged = True  # no descent direction left: a (bounded) stationary point
                break
            moved = float(np.abs(q_new - q).max())
            decrease = cost - cost_new
            q, e, jac, cost = q_new, e_new, jac_new, cost_new
            lam *= 0.1
            if moved < cfg.tolerance or decrease <= cfg.cost_tolerance * cost + 1e-16:
                converged = True
                break
        return q, converged, it, cost

    def _bounded_step(
        self,
        h: NDArray,
        hd: NDArray,
        g: NDArray,
        q: NDArray,
        free: NDArray,
        all_free: bool,
        lam: float,
    ) -> tuple[NDArray, bool]:
        """Damped Newton step on the free joints; joints the step would push past a limit are
        pinned at it and the rest re-solved (up to 4 times). Returns (q_new, ok)."""
        lo, hi = self.lower, self.upper
        a = h.copy()
        a.flat[:: self.nq + 1] += lam * hd + 1e-12
        idx = free.copy()
        delta = np.zeros(self.nq)  # moves of the pinned joints (0 for the active set)
        step = delta
        pinned = False
        for _ in range(5):
            if all_free:
                step_f, info = _dposv(a.copy(), -g)
                all_free = False  # later passes have pinned joints
            else:
                fi = np.flatnonzero(idx)
                if pinned:  # joints moved onto a limit in an earlier pass: couple them in
                    xi = np.flatnonzero(~idx)
                    rhs = -(g[fi] + a[fi[:, None], xi] @ delta[xi])
                else:  # only the active set is fixed, and it does not move
                    rhs = -g[fi]
                step_f, info = _dposv(a[fi[:, None], fi], rhs)
            if info != 0:
                return q, False
            step = delta.copy()
            step[idx] = step_f
            q_try = q + step
            over = idx & ((q_try < lo) | (q_try > hi))
            if not over.any():
                return q_try, True
            delta[over] = np.clip(q_try[over], lo[over], hi[over]) - q[over]
            pinned = True
            idx = idx & ~over
            if not idx.any():
                return q + delta, True
        return np.clip(q + step, lo, hi), True

    def retarget(
        self, landmarks_3d: NDArray, hand_rotation: NDArray, handedness: Handedness = "right"
    ) -> NDArray:
        """Hand targets for one frame: (21, 3) wrist-relative landmarks [m] in camera axes and
        camera_R_hand (3, 3) (the estimated palm frame) -> ctrl (n,) (or q when no map).

        A left hand is mirrored (palm-frame y -> -y) into the right hand the config maps."""
        r = np.asarray(hand_rotation, dtype=np.float64)
        lm = np.asarray(landmarks_3d, dtype=np.float64)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise ValueError(f"hand_rotation must be a finite (3, 3) rotation, got {r.shape}")
        if lm.shape != (21, 3):
            raise ValueError(f"landmarks_3d must have shape (21, 3), got {lm.shape}")
        if handedness not in ("left", "right"):
            raise ValueError(f"handedness must be 'left' or 'right', got {handedness!r}")
        lh = lm @ r  # rows R^T l_i: the palm frame
        if handedness == "left":
            lh = lh * _MIRROR_Y
        q, converged, it, cost = self.solve(lh)
        st = self.stats
        st.calls += 1
        st.iterations += it
        st.last_iterations = it
        st.last_cost = cost
        st.last_converged = converged
        if not np.all(np.isfinite(q)):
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
            self.q = q
        return self.ctrl(q)

    def ctrl(self, q: NDArray) -> NDArray:
        """The robot's hand actuator targets for joint positions q (identity without a map)."""
        if self.ctrl_from_q is None:
            return np.array(q, dtype=np.float64)
        return np.asarray(self.ctrl_from_q(np.asarray(q)), dtype=np.float64)

    def settings(self) -> dict:
        return {"config": self.config.to_dict(), "matches_used": len(self.matches)}
