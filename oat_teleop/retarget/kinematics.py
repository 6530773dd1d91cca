"""Robot hand kinematics for retargeting: site positions and their Jacobians at q.

Forward kinematics is MuJoCo's (`mj_kinematics` on a hand-only model: base at the world origin,
world = the robot hand frame). The translational site Jacobians come from the kinematic tree:
joint j moves site s iff j sits on the site's body or an ancestor; then d p_s / d q_j =
a_j x (p_s - c_j) for a hinge (axis a_j, anchor c_j in world) and a_j for a slide -- the
translational part of `mj_jacSite`, without its per-site calls and `mj_comPos` (tested equal to
it). At the sizes of a hand (2-20 joints) the count of numpy calls, ~1-2 us each, sets the time,
so the hot path uses a few precomputed gathers and two small matmuls.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray


class HandKinematics:
    """FK and site Jacobians of `sites` in a hand-only model with hinge/slide joints.

    The last (positions, Jacobian) pair is kept, keyed by the identity of its q array: a solve
    that starts where the previous one ended (the warm start) gets its first evaluation free.
    """

    @staticmethod
    def check_model(model: mujoco.MjModel) -> None:
        """Raise ValueError unless `model` is an MjModel with hinge/slide joints only."""
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        if model.nq != model.nv or np.any(
            (model.jnt_type != mujoco.mjtJoint.mjJNT_HINGE)
            & (model.jnt_type != mujoco.mjtJoint.mjJNT_SLIDE)
        ):
            raise ValueError("the hand model must have hinge/slide joints only (nq == nv)")

    def __init__(self, model: mujoco.MjModel, sites: Sequence[str]) -> None:
        self.check_model(model)
        names = [model.site(i).name for i in range(model.nsite)]
        missing = [s for s in sites if s not in names]
        if missing:
            raise ValueError(f"the model lacks sites {missing}; available sites: {names}")
        self.model = model
        self.data = mujoco.MjData(model)
        self.nq = n_v = model.nv
        self.sites = tuple(sites)
        limited = model.jnt_limited.astype(bool)
        self.lower = np.where(limited, model.jnt_range[:, 0], -np.inf)
        self.upper = np.where(limited, model.jnt_range[:, 1], np.inf)
        self.site_ids = np.array([names.index(s) for s in sites], dtype=np.intp)
        self.site_index = {s: k for k, s in enumerate(sites)}
        ns = len(sites)
        # Views into MjData, cached: each attribute access through the bindings costs ~1 us.
        d = self.data
        self._qpos = d.qpos
        self._site_xpos = d.site_xpos
        self._xaxis_flat = d.xaxis.reshape(-1)  # (3 nv,) view: hinge/slide joints = dofs
        self._xanchor_t = d.xanchor.T  # (3, nv) view
        mask = np.zeros((n_v, 1, ns))
        for k, sid in enumerate(self.site_ids):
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
        self._kin_q: NDArray | None = None  # the q of the cached kinematics
        self._kin: tuple[NDArray, NDArray] = (np.zeros((ns, 3)), np.zeros((3 * ns, n_v)))

    def fk(self, q: NDArray) -> NDArray:
        """(S, 3) site positions [m] at q (forward kinematics only)."""
        self._qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self._site_xpos[self.site_ids]

    def site_positions(self, q: NDArray) -> dict[str, NDArray]:
        """{site: (3,) position [m] in the hand frame} at q."""
        pos = self.fk(np.asarray(q, dtype=np.float64))
        return {s: pos[k].copy() for s, k in self.site_index.items()}

    def site_jacobians(self, q: NDArray) -> NDArray:
        """(S, 3, nv) translational Jacobians d p_s / d q at q (as `mujoco.mj_jacSite`'s jacp)."""
        pos = self.fk(np.asarray(q, dtype=np.float64))
        jt = self.joint_site_jacobian(pos)  # (3 nv, S)
        return np.ascontiguousarray(jt.reshape(self.nq, 3, -1).transpose(2, 1, 0))

    def joint_site_jacobian(self, pos: NDArray) -> NDArray:
        """(3 nv, S): entry [3j + i, s] = d p_s[i] / d q_j, right after `fk` (pos (S, 3)).
        Two small matmuls: a_j x p_s for every site, a_j x c_j for every anchor."""
        skew = self._xaxis_flat[self._skew_idx] * self._skew_sign  # (3 nv, 3): [a_j]_x rows
        own = (skew @ self._xanchor_t).reshape(-1)[self._anchor_idx]  # a_j x c_j, (3 nv,)
        jt = skew @ pos.T - own[:, None]  # a_j x (p_s - c_j)
        if self._slide.size:
            jt[self._slide_rows] = self._xaxis_flat[self._slide_rows][:, None]
        jt *= self._moves
        return jt

    def axis_major_jacobian(self, pos: NDArray) -> NDArray:
        """The site Jacobian as (3S, nv), rows i * S + s (x of all sites, then y, z)."""
        return self.joint_site_jacobian(pos).reshape(self.nq, -1).T

    def kinematics(self, q: NDArray, pos: NDArray | None = None) -> tuple[NDArray, NDArray]:
        """(S, 3) positions and the (3S axis-major, nv) Jacobian at q (`pos`: the positions when
        `fk(q)` just ran). Cached by the identity of q: pass read-only arrays."""
        if q is self._kin_q:
            return self._kin
        if pos is None:
            pos = self.fk(q)
        self._kin_q, self._kin = q, (pos, self.axis_major_jacobian(pos))
        return self._kin
