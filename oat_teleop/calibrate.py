"""Focal-length self-calibration from hand landmarks (paper Sec. III-D).

Eq. 2 with the intrinsics as unknowns too: for K frames (one image as in the paper, or a window)

    min_{f, [cx, cy], p_1..p_K}  sum_k sum_i rho(|| pi_f(v_ik + p_k) - u_ik ||)

What is observable, honestly:

- The 3D landmarks are metric and wrist-relative, so given f the hand's size fixes its depth. The
  focal length itself is seen only through *perspective*: the hand's depth extent dZ relative to
  its distance Z changes how the image shape differs from a scaled copy of the 3D shape. To first
  order (weak perspective, u ~ f X / Z) only f / Z is observable: f and the depths trade off
  exactly. The second-order term (about dZ / Z, a few percent for a hand at 0.5 m) separates them,
  so the focal error from one image is roughly (pixel noise / hand size in px) * (Z / dZ): large.
  A flat hand parallel to the image plane leaves f unobservable; tilted hands, hands close to the
  camera and many frames with different orientations help.
- A wrong *scale* of the 3D landmarks (s * v) does not bias f: (f, s * p) explains the image
  exactly, so the depths (positions) come out scaled by s and f stays right. Non-rigid shape
  errors (a detector's 3D landmarks bending the wrong way) do bias f, through the same weak
  perspective channel: this is why calibrating on detector output can be worse than the guess
  (paper Table II: 31.8 % with MediaPipe).

The result reports this: `focal_std_px` (from the Gauss-Newton covariance scaled by the residual
variance), `condition_number` of the column-scaled Jacobian and `focal_depth_correlation` (mean
|corr(f, z_k)|; near 1 = the ambiguity dominates). `observable` is a plain rule on them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from oat_teleop.types import CameraIntrinsics, HandFrame
from oat_teleop.wrist import WristEstimator


@dataclass(frozen=True)
class CalibrationResult:
    """intrinsics: the calibrated camera when the focal is `observable`, else the initial one,
    kept (an unobservable focal is no answer: `summary()` says so); estimate: the optimiser's
    camera either way (diagnostics only when not observable); positions (K, 3) [m]: wrist per
    frame (camera frame) under `estimate`; focal_px: the estimate's focal; focal_std_px:
    1-sigma focal uncertainty; condition_number: of the column-scaled Jacobian;
    focal_depth_correlation: mean |corr(f, z_k)| in the covariance; rms_px: reprojection error."""

    estimate: CameraIntrinsics
    initial: CameraIntrinsics
    positions: NDArray
    focal_px: float
    focal_std_px: float
    condition_number: float
    focal_depth_correlation: float
    rms_px: float
    num_frames: int
    iterations: int
    success: bool
    message: str

    @property
    def relative_focal_std(self) -> float:
        return self.focal_std_px / self.focal_px

    @property
    def observable(self) -> bool:
        """f is pinned down to better than 10 % (1 sigma) and the solve succeeded."""
        return self.success and np.isfinite(self.focal_std_px) and self.relative_focal_std < 0.10

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The calibrated camera if the focal is observable, else the initial one (kept)."""
        return self.estimate if self.observable else self.initial

    def summary(self) -> str:
        pct = 100 * self.relative_focal_std
        state = (
            "observable"
            if self.observable
            else f"POORLY OBSERVABLE: not used, keeping f = {self.initial.fx:.1f} px"
        )
        return (
            f"f = {self.focal_px:.1f} px +- {self.focal_std_px:.1f} ({pct:.1f} %), "
            f"{self.num_frames} frames, rms {self.rms_px:.2f} px, "
            f"cond {self.condition_number:.3g}, |corr(f, z)| {self.focal_depth_correlation:.3f}, "
            f"{state}"
        )


class FocalCalibrator:
    """Joint focal (+ optional principal point) and wrist-position estimation.

    Args:
        initial: the starting intrinsics (e.g. `CameraIntrinsics.default_guess`).
        estimate_principal_point: also solve for (cx, cy) (needs many varied frames).
        loss: robust loss on each landmark's pixel distance ("huber", "soft_l1", "cauchy",
            "linear").
        loss_scale_px: its scale [px].
        max_frames: window length of `add()`.
        focal_bounds: [px] search interval for f.
    """

    def __init__(
        self,
        initial: CameraIntrinsics,
        estimate_principal_point: bool = False,
        loss: str = "huber",
        loss_scale_px: float = 2.0,
        max_frames: int = 60,
        focal_bounds: tuple[float, float] = (50.0, 20000.0),
    ) -> None:
        if loss not in ("huber", "soft_l1", "cauchy", "linear"):
            raise ValueError(f"loss must be one of huber, soft_l1, cauchy, linear; got {loss!r}")
        if not 0 < focal_bounds[0] < initial.fx < focal_bounds[1]:
            raise ValueError(f"the initial focal {initial.fx} must lie inside {focal_bounds}")
        self.initial = initial
        self.estimate_principal_point = bool(estimate_principal_point)
        self.loss = loss
        self.loss_scale_px = float(loss_scale_px)
        self.focal_bounds = focal_bounds
        self._window: deque[HandFrame] = deque(maxlen=int(max_frames))

    def reset(self) -> None:
        self._window.clear()

    def add(self, frame: HandFrame) -> None:
        """Append a frame to the sliding window used by `calibrate()` without arguments."""
        self._window.append(frame)

    def calibrate(self, frames: Sequence[HandFrame] | None = None) -> CalibrationResult:
        """Calibrate on `frames` (default: the window of `add()`); one frame is allowed."""
        frames = list(self._window) if frames is None else list(frames)
        if not frames:
            raise ValueError("calibrate() needs at least one HandFrame")
        k0 = self.initial
        for f in frames:
            if not isinstance(f, HandFrame):
                raise ValueError(f"frames must be HandFrames, got {type(f).__name__}")
            if tuple(f.image_size) != (k0.width, k0.height):
                raise ValueError(
                    f"frame image_size {f.image_size} differs from the intrinsics' "
                    f"{(k0.width, k0.height)}"
                )
        l2 = np.stack([f.landmarks_2d for f in frames])  # (K, N, 2)
        l3 = np.stack([f.landmarks_3d for f in frames])  # (K, N, 3)
        return self._solve(l2, l3)

    # ------------------------------------------------------------------ solver
    def _robust(self, r: NDArray) -> tuple[NDArray, float]:
        """IRLS weights (K, N) and the robust cost for per-landmark pixel distances r (K, N)."""
        k = self.loss_scale_px
        if self.loss == "linear":
            return np.ones_like(r), float(0.5 * (r * r).sum())
        if self.loss == "huber":
            w = np.minimum(1.0, k / np.maximum(r, 1e-12))
            cost = np.where(r <= k, 0.5 * r * r, k * r - 0.5 * k * k)
        elif self.loss == "cauchy":
            w = 1.0 / (1.0 + (r / k) ** 2)
            cost = 0.5 * k * k * np.log1p((r / k) ** 2)
        else:  # soft_l1
            w = 1.0 / np.sqrt(1.0 + (r / k) ** 2)
            cost = k * k * (np.sqrt(1.0 + (r / k) ** 2) - 1.0)
        return w, float(cost.sum())

    def _solve(self, l2: NDArray, l3: NDArray) -> CalibrationResult:
        """Levenberg-Marquardt with IRLS weights on the block structure: the few intrinsics
        are solved through the Schur complement of the per-frame 3x3 position blocks."""
        k0 = self.initial
        n_frames, n_pts = l2.shape[:2]
        pp = self.estimate_principal_point
        n_g = 3 if pp else 1
        aspect = k0.fy / k0.fx
        est = WristEstimator(k0, beta2=0.0)
        p = np.array([est.solve(a, b).position for a, b in zip(l2, l3, strict=True)])
        zmin = -l3[:, :, 2].min(axis=1) + 0.02  # every landmark >= 2 cm in front
        p[:, 2] = np.maximum(p[:, 2], zmin + 1e-3)
        g = np.array([np.log(k0.fx), k0.cx, k0.cy][:n_g])
        log_lo, log_hi = np.log(self.focal_bounds[0]), np.log(self.focal_bounds[1])

        def evaluate(g: NDArray, p: NDArray):
            f = float(np.exp(g[0]))
            cx, cy = (float(g[1]), float(g[2])) if pp else (k0.cx, k0.cy)
            pts = l3 + p[:, None, :]
            iz = 1.0 / pts[..., 2]
            xs, ys = pts[..., 0] * iz, pts[..., 1] * iz
            ru = f * xs + cx - l2[..., 0]
            rv = aspect * f * ys + cy - l2[..., 1]
            return f, ru, rv, xs, ys, iz

        def system(g: NDArray, p: NDArray):
            f, ru, rv, xs, ys, iz = evaluate(g, p)
            fy = aspect * f
            w, cost = self._robust(np.sqrt(ru * ru + rv * rv))
            # Jacobians per landmark: global (K, N, 2, G) and position (K, N, 2, 3)
            jg = np.zeros((n_frames, n_pts, 2, n_g))
            jg[..., 0, 0] = f * xs
            jg[..., 1, 0] = fy * ys
            if pp:
                jg[..., 0, 1] = 1.0
                jg[..., 1, 2] = 1.0
            jp = np.zeros((n_frames, n_pts, 2, 3))
            jp[..., 0, 0] = f * iz
            jp[..., 0, 2] = -f * xs * iz
            jp[..., 1, 1] = fy * iz
            jp[..., 1, 2] = -fy * ys * iz
            r = np.stack([ru, rv], axis=-1)  # (K, N, 2)
            a = np.einsum("kn,knig,knih->gh", w, jg, jg)
            bb = np.einsum("kn,knig,knij->kgj", w, jg, jp)  # (K, G, 3)
            d = np.einsum("kn,knij,knil->kjl", w, jp, jp)  # (K, 3, 3)
            gg = np.einsum("kn,knig,kni->g", w, jg, r)
            gp = np.einsum("kn,knij,kni->kj", w, jp, r)  # (K, 3)
            return cost, (a, bb, d, gg, gp), r

        cost, sysm, _ = system(g, p)
        lam = 1e-3
        it = 0
        success = False
        message = "max iterations reached"
        eye3 = np.eye(3)
        for it in range(1, 101):  # noqa: B007 - reported below
            a, bb, d, gg, gp = sysm
            improved = False
            while lam < 1e12:
                dd = d + lam * (np.einsum("kii->ki", d)[:, :, None] * eye3 + 1e-12 * eye3)
                dinv = np.linalg.inv(dd)  # (K, 3, 3)
                ad = a + lam * np.diag(np.diag(a))
                s_mat = ad - np.einsum("kgj,kjl,khl->gh", bb, dinv, bb)
                rhs = -gg + np.einsum("kgj,kjl,kl->g", bb, dinv, gp)
                try:
                    dg = np.linalg.solve(s_mat, rhs)
                except np.linalg.LinAlgError:
                    lam *= 10.0
                    continue
                dp = -np.einsum("kjl,kl->kj", dinv, gp + np.einsum("kgj,g->kj", bb, dg))
                g_new = g + dg
                g_new[0] = np.clip(g_new[0], log_lo, log_hi)
                p_new = p + dp
                if np.all(p_new[:, 2] >= zmin) and np.all(np.isfinite(p_new)):
                    cost_new, sys_new, _ = system(g_new, p_new)
                    if cost_new <= cost:
                        improved = True
                        break
                lam *= 10.0
            if not improved:
                success, message = True, "no further decrease (converged)"
                break
            rel = (cost - cost_new) / max(cost, 1e-300)
            step = max(float(np.abs(dg).max()), float(np.abs(dp).max()))
            g, p, cost, sysm = g_new, p_new, cost_new, sys_new
            lam = max(lam * 0.3, 1e-12)
            if rel < 1e-12 or step < 1e-10:
                success, message = True, "converged"
                break
        return self._result(g, p, sysm, evaluate, it, success, message)

    def _result(self, g, p, sysm, evaluate, it, success, message) -> CalibrationResult:
        """Assemble the result and the observability figures from the final normal equations."""
        k0 = self.initial
        pp = self.estimate_principal_point
        n_g = g.size
        n_frames = p.shape[0]
        f, ru, rv, *_ = evaluate(g, p)
        a, bb, d, _, _ = sysm
        n = n_g + 3 * n_frames
        h = np.zeros((n, n))
        h[:n_g, :n_g] = a
        for k in range(n_frames):
            c = n_g + 3 * k
            h[:n_g, c : c + 3] = bb[k]
            h[c : c + 3, :n_g] = bb[k].T
            h[c : c + 3, c : c + 3] = d[k]
        m = 2 * ru.size
        r2 = float((ru * ru).sum() + (rv * rv).sum())
        sigma2 = r2 / max(m - n, 1)
        scale = np.sqrt(np.maximum(np.diag(h), 1e-300))
        hs = h / np.outer(scale, scale)
        ev = np.linalg.eigvalsh(hs)
        cond = float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0 else float("inf")
        try:
            cov = np.linalg.inv(h) * sigma2
            f_std = float(f * np.sqrt(max(cov[0, 0], 0.0)))  # through d(log f)
            zi = n_g + 2 + 3 * np.arange(n_frames)
            denom = np.sqrt(np.maximum(cov[0, 0] * cov[zi, zi], 1e-300))
            corr = float(np.mean(np.abs(cov[0, zi] / denom)))
        except np.linalg.LinAlgError:
            f_std, corr = float("inf"), 1.0
        cx, cy = (float(g[1]), float(g[2])) if pp else (k0.cx, k0.cy)
        aspect = k0.fy / k0.fx
        return CalibrationResult(
            estimate=CameraIntrinsics(f, aspect * f, cx, cy, k0.width, k0.height),
            initial=k0,
            positions=p.copy(),
            focal_px=f,
            focal_std_px=f_std,
            condition_number=cond,
            focal_depth_correlation=corr,
            rms_px=float(np.sqrt(r2 / ru.size)),
            num_frames=n_frames,
            iterations=int(it),
            success=bool(success),
            message=message,
        )


def calibrate_focal(
    frames: Sequence[HandFrame], initial: CameraIntrinsics, **kwargs: object
) -> CalibrationResult:
    """One-shot `FocalCalibrator(initial, **kwargs).calibrate(frames)`."""
    return FocalCalibrator(initial, **kwargs).calibrate(frames)  # type: ignore[arg-type]
