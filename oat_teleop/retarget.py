"""Hand retargeting, paper Eq. 1: human landmarks -> robot hand joint targets.

    q* = argmin_q  sum_i w_i || alpha * v_i - f_i(q) ||^2 + beta * || q - q_prev ||^2
         s.t. q_lo <= q <= q_hi

v_i are human key vectors (landmark b minus landmark a) expressed in the estimated hand frame and
rotated into the robot hand frame by the config's fixed `robot_R_human`; f_i(q) the matching robot
vectors (site B minus site A, or the site itself from the hand base) from MuJoCo forward
kinematics (`mj_kinematics`), with analytic Jacobians from the joint axes and anchors it computes
(a_j x (p - c_j) per hinge: the translational part of `mj_jacSite`, tested equal to it). A
"distance" match compares only lengths (`alpha * |v_i| + offset` against `|f_i(q)|`), e.g. the
thumb-index distance for a gripper.

The solver is a bounded Levenberg-Marquardt (Gauss-Newton with damping on the free set of an
active-set projection), warm-started from the previous solution (whose kinematics it reuses).
Non-convergence is counted in `stats` and flagged in `last_converged`; the best iterate found is
returned, never a stale one. Per frame it costs ~0.3 ms (2F-85) to ~0.85 ms (Shadow, 18 joints)
on a 2-core CPU (benchmarks/README.md): at these sizes the count of numpy calls, ~1-2 us each,
sets the time, which is why the hot path avoids small reductions and gathers.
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

from oat_teleop.types import Handedness, all_finite

MatchKind = Literal["vector", "distance"]


def _dposv(a: NDArray, b: NDArray, overwrite: bool = True) -> tuple[NDArray, int]:
    """Solve the SPD system a x = b with LAPACK's Cholesky (less call overhead than numpy);
    `a` is overwritten unless `overwrite` is False."""
    _, x, info = _lapack_dposv(a, b, lower=0, overwrite_a=int(overwrite), overwrite_b=0)
    return x, int(info)


def _any(mask: NDArray) -> bool:
    """mask.any() for a small boolean vector, ~5x cheaper (the method's dispatch costs ~2 us,
    more than the solver's arithmetic at this size)."""
    return True in mask.tolist()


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
        self._site_ids = np.array([site_names.index(s) for s in sites], dtype=np.intp)
        self._site_index = {s: k for k, s in enumerate(sites)}
        ns, n_v = len(sites), model.nv
        # Views into MjData, cached: each attribute access through the bindings costs ~1 us,
        # which dominates a solve of a few joints.
        d = self.data
        self._qpos = d.qpos
        self._site_xpos = d.site_xpos
        self._xaxis_flat = d.xaxis.reshape(-1)  # (3 nv,) view: hinge/slide joints = dofs
        self._xanchor_t = d.xanchor.T  # (3, nv) view
        # Analytic Jacobians from the kinematic tree: joint j moves site s iff j sits on the
        # site's body or an ancestor; then d p_s / d q_j = a_j x (p_s - c_j) for a hinge (axis
        # a_j, anchor c_j in world) and a_j for a slide -- the translational part of
        # mj_jacSite, without its per-site calls and mj_comPos.
        mask = np.zeros((model.nv, 1, ns))
        for k, sid in enumerate(self._site_ids):
            b = int(model.site_bodyid[sid])
            while b > 0:
                mask[model.jnt_bodyid == b, 0, k] = 1.0
                b = int(model.body_parentid[b])
        self._moves = np.repeat(mask, 3, axis=1).reshape(3 * n_v, ns)  # row 3j + axis
        # skew(a) = [[0, -a2, a1], [a2, 0, -a0], [-a1, a0, 0]] gathered from the flat axes;
        # the rows of all joints stacked: (3 nv, 3)
        j3 = 3 * np.arange(n_v)[:, None, None]
        self._skew_idx = (j3 + np.array([[0, 2, 1], [2, 0, 0], [1, 0, 0]])).reshape(-1, 3)
        self._skew_sign = np.tile([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]], (n_v, 1))
        # where a_j x c_j lands in (skew rows) @ (anchors): row 3j + i, column j
        self._anchor_idx = np.arange(3 * n_v) * n_v + np.repeat(np.arange(n_v), 3)
        self._slide = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE)
        self._slide_rows = (3 * self._slide[:, None] + np.arange(3)).reshape(-1)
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
        self._kin_q: NDArray | None = None  # the q of the cached kinematics
        self._clipped = False  # the last step left a joint on a limit
        self._kin: tuple[NDArray, NDArray] = (np.zeros((ns, 3)), np.zeros((3 * ns, n_v)))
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
        self.q.flags.writeable = False  # read-only: the cached kinematics are keyed by it
        self.stats = RetargetStats()

    # ------------------------------------------------------------------ kinematics
    def site_positions(self, q: NDArray) -> dict[str, NDArray]:
        """{site: (3,) position [m] in the hand frame} for the matched sites at q."""
        pos = self._fk(np.asarray(q, dtype=np.float64))
        return {s: pos[k].copy() for s, k in self._site_index.items()}

    def _fk(self, q: NDArray) -> NDArray:
        """(S, 3) matched site positions [m] at q (forward kinematics only)."""
        self._qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self._site_xpos[self._site_ids]

    def site_jacobians(self, q: NDArray) -> NDArray:
        """(S, 3, nv) translational Jacobians d p_s / d q of the matched sites at q (the same
        as `mujoco.mj_jacSite`'s jacp, from the joint axes and anchors of the tree)."""
        self._fk(np.asarray(q, dtype=np.float64))
        jt = self._joint_site_jacobian(self._site_xpos[self._site_ids])  # (3 nv, S)
        return np.ascontiguousarray(jt.reshape(self.nq, 3, -1).transpose(2, 1, 0))

    def _joint_site_jacobian(self, pos: NDArray) -> NDArray:
        """(3 nv, S): entry [3j + i, s] = d p_s[i] / d q_j, after forward kinematics; pos
        (S, 3). Two small matmuls: a_j x p_s for every site, a_j x c_j for every anchor."""
        skew = self._xaxis_flat[self._skew_idx] * self._skew_sign  # (3 nv, 3): [a_j]_x rows
        own = (skew @ self._xanchor_t).reshape(-1)[self._anchor_idx]  # a_j x c_j, (3 nv,)
        jt = skew @ pos.T - own[:, None]  # a_j x (p_s - c_j)
        if self._slide.size:
            jt[self._slide_rows] = self._xaxis_flat[self._slide_rows][:, None]
        jt *= self._moves
        return jt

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

    def _kinematics(self, q: NDArray, pos: NDArray | None = None) -> tuple[NDArray, NDArray]:
        """(S, 3) site positions and the (3S axis-major, nv) site Jacobian at q (`pos`: the
        positions when forward kinematics at q just ran). The last result is kept: a solve
        starts where the previous one ended (the warm start), so its first evaluation is
        free."""
        if q is self._kin_q:
            return self._kin
        if pos is None:
            pos = self._fk(q)
        self._kin_q, self._kin = q, (pos, self._axis_major_jacobian(pos))
        return self._kin

    def _axis_major_jacobian(self, pos: NDArray) -> NDArray:
        """The site Jacobian as (3S, nv), rows i * S + s, as the selection rows expect."""
        return self._joint_site_jacobian(pos).reshape(self.nq, -1).T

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
        cost). Does not update the warm start."""
        lh = np.asarray(landmarks_hand, dtype=np.float64)
        if lh.shape != (21, 3):
            raise ValueError(f"landmarks must have shape (21, 3), got {lh.shape}")
        if not all_finite(lh):
            raise ValueError("landmarks contain NaN or inf; drop the frame")
        qp = self.q if q_prev is None else np.array(q_prev, dtype=np.float64)
        return self._solve(lh @ self._rrh.T, qp)

    def _solve(self, lv: NDArray, qp: NDArray) -> tuple[NDArray, bool, int, float]:
        """`solve` for validated (21, 3) landmarks in robot axes.

        Written for small problems (2-20 joints), where each numpy call's overhead (~1 us)
        costs more than its arithmetic: the kinematics at the warm start come from the last
        solve, a rejected trial step costs forward kinematics only (no Jacobian), and the
        active-set bookkeeping runs only while a joint sits on a limit."""
        tv_w, td = self._targets_w(lv)
        cfg = self.config
        beta, tol, ctol = cfg.beta, cfg.tolerance, cfg.cost_tolerance
        lo, hi = self.lower, self.upper
        diag = slice(None, None, self.nq + 1)
        q = qp
        pos, jt = self._kinematics(q)
        e, dvec = self._errors(pos, tv_w, td)
        jac = self._jacobian(jt, dvec)
        cost = float(e @ e)  # + beta * |q - qp|^2, zero at the start
        on_limit = _any((q <= lo) | (q >= hi))
        d = None  # q - qp, None while zero
        lam = cfg.damping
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
        return q, converged, it, cost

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
        q, converged, it, cost = self._solve(lm @ to_robot, self.q)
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
