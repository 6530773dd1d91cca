"""Wrist pose in the camera frame from one HandFrame (paper Sec. III-B).

Rotation: a least-squares plane through the palm landmarks (0, 5, 9, 13, 17). Position: Eq. 2,
the reprojection of `landmarks_3d + p` through the intrinsics matched to `landmarks_2d`:

    p* = argmin_p  sum_i rho(|| pi(v_i^w + p) - u_i ||)  +  beta2 * || p - p_prev ||^2

with rho a robust loss on each landmark's pixel distance (Huber or Cauchy; the paper writes the
plain, unsquared distance, which Huber approaches for large residuals), beta2 [px^2 / m^2] the
velocity penalty. Three unknowns: a closed-form linear initialisation (exact for noise-free data)
and a few iteratively reweighted Gauss-Newton steps solve it (about 0.1-0.2 ms in plain Python).

With `refit=True` the detector's 3D hand is first refitted to its own 2D landmarks
(`oat_teleop.refit`, issue 13): MediaPipe's 3D rotation and shape are its main error, and the
refitted hand, not MediaPipe's, goes into Eq. 2. It is not the default: on single images
under the realistic error model it cuts the wrist error ~3x and on the real video it halves the
frame-to-frame jitter, but within an episode its depth wanders about twice as much as Eq. 2's
(its depth follows the hand's image size), and through the clutch mapping only that motion
reaches the robot: the synthetic operator's stack success drops (benchmarks/README.md,
"Synthetic operator under the realistic detector model"; `benchmarks/wrist_wander.py`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from oat_teleop.refit import HandRefit, HandShape, RefitResult
from oat_teleop.types import PALM, CameraIntrinsics, Handedness, HandFrame, WristPose

RobustLoss = Literal["huber", "cauchy", "l2"]


def palm_rotation(landmarks_3d: NDArray, handedness: Handedness) -> NDArray:
    """camera_R_hand (3, 3) from (21, 3) landmarks [m] in camera axes (wrist-relative or not).

    Columns (see `hand_model`): x from the wrist towards the middle MCP projected into the
    least-squares palm plane through landmarks 0, 5, 9, 13, 17; z the plane normal pointing out
    of the palm (the palmar side, where the fingers flex); y = z x x. A left hand is a mirrored
    right hand: if M mirrors the landmarks, R_left(M l) = M R_right(l) diag(1, -1, 1).

    Raises ValueError for a wrong shape, non-finite values or a degenerate (collinear) palm.
    """
    lm = np.asarray(landmarks_3d, dtype=np.float64)
    if lm.shape != (21, 3):
        raise ValueError(f"landmarks_3d must have shape (21, 3), got {lm.shape}")
    if handedness not in ("left", "right"):
        raise ValueError(f"handedness must be 'left' or 'right', got {handedness!r}")
    if not np.isfinite(lm[list(PALM)]).all():
        raise ValueError("palm landmarks contain NaN or inf; drop the frame")
    return _palm_rotation(lm.tolist(), handedness == "left")


def _palm_rotation(lm: list, left: bool) -> NDArray:
    """palm_rotation on validated landmarks as a list of 21 [x, y, z], in plain floats (numpy
    per-call overhead dominates at this size)."""
    pts = [lm[i] for i in PALM]  # 5 x [x, y, z]
    mx = sum(q[0] for q in pts) / 5.0
    my = sum(q[1] for q in pts) / 5.0
    mz = sum(q[2] for q in pts) / 5.0
    c00 = c01 = c02 = c11 = c12 = c22 = 0.0
    for qx, qy, qz in pts:
        dx, dy, dz = qx - mx, qy - my, qz - mz
        c00 += dx * dx
        c01 += dx * dy
        c02 += dx * dz
        c11 += dy * dy
        c12 += dy * dz
        c22 += dz * dz
    evals, n = _plane_normal((c00, c01, c02, c11, c12, c22))
    if evals[2] < 1e-10 or evals[1] < 1e-4 * evals[2]:
        raise ValueError(
            f"degenerate palm: landmarks 0, 5, 9, 13, 17 are (nearly) collinear or coincident "
            f"(scatter eigenvalues {[round(v, 8) for v in evals]} m^2); no palm plane can be "
            "fitted"
        )
    w, i5, m9, _, p17 = pts
    side = _cross3(
        (i5[0] - w[0], i5[1] - w[1], i5[2] - w[2]), (p17[0] - w[0], p17[1] - w[1], p17[2] - w[2])
    )  # out of the palm for a right hand
    sgn = n[0] * side[0] + n[1] * side[1] + n[2] * side[2]
    if (sgn < 0.0) != left:
        n = (-n[0], -n[1], -n[2])
    x = (m9[0] - w[0], m9[1] - w[1], m9[2] - w[2])
    xn = x[0] * n[0] + x[1] * n[1] + x[2] * n[2]
    x = (x[0] - xn * n[0], x[1] - xn * n[1], x[2] - xn * n[2])
    nx = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) ** 0.5
    if nx < 1e-5:
        raise ValueError("degenerate palm: the wrist-to-middle-MCP direction is along the normal")
    x = (x[0] / nx, x[1] / nx, x[2] / nx)
    y = _cross3(n, x)
    return np.array([[x[0], y[0], n[0]], [x[1], y[1], n[1]], [x[2], y[2], n[2]]])


def _cross3(a: tuple | list, b: tuple | list) -> tuple[float, float, float]:
    """Cross product of two 3-sequences of floats (np.cross costs ~50 us per call)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _plane_normal(c: tuple) -> tuple[list[float], tuple[float, float, float]]:
    """Eigenvalues (ascending) of the symmetric 3x3 scatter matrix c = (c00, c01, c02, c11,
    c12, c22) and the unit eigenvector of the smallest: the least-squares plane normal. Closed
    form (trigonometric); numpy's eigh when eigenvalues nearly coincide."""
    a00, a01, a02, a11, a12, a22 = c
    q = (a00 + a11 + a22) / 3.0
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = ((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1) / 6.0) ** 0.5
    if p > 1e-15:
        det = (
            b00 * (b11 * b22 - a12 * a12)
            - a01 * (a01 * b22 - a12 * a02)
            + a02 * (a01 * a12 - b11 * a02)
        )
        r = min(1.0, max(-1.0, det / (2.0 * p * p * p)))
        phi = math.acos(r) / 3.0
        l_hi = q + 2.0 * p * math.cos(phi)
        l_lo = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
        l_mid = 3.0 * q - l_hi - l_lo
        # rows of (C - l_lo I); their largest cross product spans the null space
        r0 = (a00 - l_lo, a01, a02)
        r1 = (a01, a11 - l_lo, a12)
        r2 = (a02, a12, a22 - l_lo)
        best, nb2 = None, -1.0
        for v in (_cross3(r0, r1), _cross3(r0, r2), _cross3(r1, r2)):
            v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
            if v2 > nb2:
                best, nb2 = v, v2
        nb = math.sqrt(nb2)
        gap = l_mid - l_lo
        if nb > 1e-12 * max(1.0, l_hi * l_hi) and gap > 1e-9 * max(l_hi, 1e-30):
            return [l_lo, l_mid, l_hi], (best[0] / nb, best[1] / nb, best[2] / nb)
    m = np.array([[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]])
    w, v = np.linalg.eigh(m)
    return w.tolist(), tuple(v[:, 0].tolist())


@dataclass(frozen=True)
class WristSolution:
    """Result of one Eq. 2 solve: position [m] (3,), iterations, convergence; `rms_px`, the
    rms reprojection error [px] at the position, is computed when first read (the per-frame
    path does not need it)."""

    position: NDArray
    iterations: int
    converged: bool
    _rows: list = field(default_factory=list, repr=False, compare=False)
    _focal: tuple[float, float] = field(default=(1.0, 1.0), repr=False, compare=False)
    _rms: float | None = field(default=None, repr=False, compare=False)
    _zmin: float = field(default=0.0, repr=False, compare=False)  # nearest landmark's v_z [m]

    @functools.cached_property
    def rms_px(self) -> float:
        if self._rms is not None:
            return self._rms
        return _rms_px(self._rows, self._focal, self.position.tolist())


def _rms_px(rows: list, focal: tuple[float, float], p: list) -> float:
    """rms pixel distance of pi(v_i + p) to u_i; rows (du, dv, x, y, z) with du = u - cx."""
    fx, fy = focal
    px, py, pz = p
    ss = 0.0
    for du, dv, x, y, z in rows:
        zz = z + pz
        if zz <= 1e-9:
            return float("inf")
        iz = 1.0 / zz
        eu, ev = fx * (x + px) * iz - du, fy * (y + py) * iz - dv
        ss += eu * eu + ev * ev
    return math.sqrt(ss / len(rows))


class WristEstimator:
    """Eq. 2 wrist position plus palm-plane rotation, one HandFrame at a time.

    Args:
        intrinsics: camera intrinsics for the frames' image size.
        beta2: velocity penalty weight [px^2 / m^2] on ||p - p_prev||^2 (0 disables it).
        initial_depth: [m] depth of the start point on the wrist's viewing ray, used when the
            linear initialisation is unusable (the paper starts every solve there).
        loss: robust loss on each landmark's pixel distance.
        loss_scale_px: the robust loss's scale [px] (Huber threshold / Cauchy width).
        max_iterations: Gauss-Newton steps after the linear initialisation (IRLS converges
            linearly once some landmarks are in the robust loss's tail: 3 steps leave a few um,
            far below the detector noise).
        tolerance: [m] stop when a step is shorter.
        min_depth: [m] every landmark must be at least this far in front of the camera.
        use_linear_init: start from the closed-form solution (True) or, like the paper, from
            the previous position / `initial_depth` on the wrist's ray (False).
        refit: (off by default, see the module docstring) first refit the detector's 3D hand
            to its 2D landmarks (`oat_teleop.refit`: the operator's articulated hand, global
            rotation and bone directions free, the detector's 3D as the prior), then Eq. 2 on
            the refitted hand. False: Eq. 2 on the detector's 3D as given (the paper).
        hand_scale: the operator's hand size for the refit, relative to the adult average
            (`refit.MODEL_HAND_LENGTH_M`, 0.187 m from the wrist to the middle-finger tip): a
            hand 5 % bigger than assumed is placed 5 % too close.
        refit_rotation: also take the wrist rotation from the refit (else from the detector's
            palm plane: in closed loop the refit's rotation, though closer to the truth on
            average, jitters more frame to frame, and the synthetic operator's stack success
            dropped with it).
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        beta2: float = 1.0e4,
        initial_depth: float = 0.5,
        loss: RobustLoss = "huber",
        loss_scale_px: float = 3.0,
        max_iterations: int = 3,
        tolerance: float = 1e-6,
        min_depth: float = 0.02,
        use_linear_init: bool = True,
        refit: bool = False,
        hand_scale: float = 1.0,
        refit_rotation: bool = False,
    ) -> None:
        if not isinstance(intrinsics, CameraIntrinsics):
            raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(intrinsics)}")
        if loss not in ("huber", "cauchy", "l2"):
            raise ValueError(f"loss must be one of 'huber', 'cauchy', 'l2', got {loss!r}")
        if beta2 < 0 or initial_depth <= 0 or loss_scale_px <= 0 or max_iterations < 1:
            raise ValueError(
                "need beta2 >= 0, initial_depth > 0, loss_scale_px > 0, max_iterations >= 1; got "
                f"{beta2}, {initial_depth}, {loss_scale_px}, {max_iterations}"
            )
        self.intrinsics = intrinsics
        self.beta2 = float(beta2)
        self.initial_depth = float(initial_depth)
        self.loss: RobustLoss = loss
        self.loss_scale_px = float(loss_scale_px)
        self.max_iterations = int(max_iterations)
        self.tolerance = float(tolerance)
        self.min_depth = float(min_depth)
        self.use_linear_init = bool(use_linear_init)
        self.refit_rotation = bool(refit_rotation)
        self.refit = HandRefit(intrinsics, HandShape.from_model(hand_scale)) if refit else None
        self.reset()

    def reset(self) -> None:
        """Forget the previous position (the velocity term restarts) and the statistics."""
        self._prev_position: NDArray | None = None
        self._prev_rotation: NDArray | None = None
        self.last_error: str | None = None
        self.last_solution: WristSolution | None = None
        self.last_refit: RefitResult | None = None
        self._prev_refit: RefitResult | None = None
        self._prev_hand: str | None = None
        self.num_frames = 0
        self.num_refit_failures = 0
        self.num_invalid = 0

    def settings(self) -> dict:
        return {
            "intrinsics": self.intrinsics.to_dict(),
            "beta2_px2_per_m2": self.beta2,
            "initial_depth_m": self.initial_depth,
            "loss": self.loss,
            "loss_scale_px": self.loss_scale_px,
            "max_iterations": self.max_iterations,
            "min_depth_m": self.min_depth,
            "use_linear_init": self.use_linear_init,
            "refit": None if self.refit is None else self.refit.settings(),
            "refit_rotation": self.refit_rotation,
        }

    # ------------------------------------------------------------------ Eq. 2
    def solve(
        self, landmarks_2d: NDArray, landmarks_3d: NDArray, p_prev: NDArray | None = None
    ) -> WristSolution:
        """Solve Eq. 2 for (21, 2) pixels and (21, 3) wrist-relative metres; p_prev (3,) [m]
        enables the velocity term. Raises ValueError for wrong shapes or non-finite input."""
        l2 = np.asarray(landmarks_2d, dtype=np.float64)
        l3 = np.asarray(landmarks_3d, dtype=np.float64)
        if l2.ndim != 2 or l2.shape[1] != 2 or l3.shape != (l2.shape[0], 3) or len(l2) < 3:
            raise ValueError(
                f"need landmarks_2d of shape (N, 2) and landmarks_3d (N, 3), N >= 3; got "
                f"{l2.shape}, "
                f"{l3.shape}"
            )
        if not (np.all(np.isfinite(l2)) and np.all(np.isfinite(l3))):
            raise ValueError("landmarks contain NaN or inf; drop the frame")
        return self._solve(l2.tolist(), l3.tolist(), p_prev)

    def _solve(self, l2: list, l3: list, p_prev: NDArray | None) -> WristSolution:
        """Eq. 2 on validated input as Python lists, l2 N x [u, v] [px], l3 N x [x, y, z] [m].

        Plain-float loops: with 21 landmarks they run several times faster than the same
        arithmetic as numpy calls, whose per-call overhead dominates at this size. Each
        Gauss-Newton pass accumulates nine sums; the 3x3 normal equations
            [[fx^2 S0, 0, -fx^2 Sx], [0, fy^2 S0, -fy^2 Sy], [., ., fx^2 Sxx + fy^2 Syy]]
        (+ beta2 I) follow from them in closed form (S: IRLS-weighted sums over landmarks of
        1/z^2, x/z^3, ... in normalised image coordinates)."""
        k = self.intrinsics
        fx, fy, cx, cy = k.fx, k.fy, k.cx, k.cy
        n = len(l2)
        rows = []  # (du, dv, x, y, z) per landmark, du = u - cx
        # linear initialisation: rows [fx, 0, -du] p = du z - fx x ; [0, fy, -dv] p = dv z - fy y,
        # normal equations [[a00, 0, a02], [0, a11, a12], [a02, a12, a22]] p = b in closed form
        sdu = sdv = a22 = sbu = sbv = b2 = 0.0
        zmin = math.inf
        for (u, v), (x, y, z) in zip(l2, l3, strict=True):
            du, dv = u - cx, v - cy
            rows.append((du, dv, x, y, z))
            if z < zmin:
                zmin = z
            bu, bv = du * z - fx * x, dv * z - fy * y
            sdu += du
            sdv += dv
            a22 += du * du + dv * dv
            sbu += bu
            sbv += bv
            b2 -= du * bu + dv * bv
        focal = (fx, fy)
        p = None
        if self.use_linear_init:
            a00, a11 = fx * fx * n, fy * fy * n
            a02, a12, b0, b1 = -fx * sdu, -fy * sdv, fx * sbu, fy * sbv
            s22 = a22 - a02 * a02 / a00 - a12 * a12 / a11
            if s22 > 1e-12 * max(a22, 1e-300):
                pz = (b2 - a02 * b0 / a00 - a12 * b1 / a11) / s22
                p = [(b0 - a02 * pz) / a00, (b1 - a12 * pz) / a11, pz]
                if not all(map(math.isfinite, p)):
                    p = None
                elif zmin + pz <= self.min_depth:
                    # the global least-squares fit puts the hand behind the camera: the 2D and
                    # 3D landmarks are inconsistent; report it rather than polish a spurious
                    # local minimum
                    return WristSolution(np.array(p), 0, False, rows, focal, float("inf"), zmin)
        if p is None:
            # the paper's start: on the wrist's ray at initial_depth (or the previous position)
            if p_prev is not None:
                p = [float(v) for v in p_prev]
            else:
                d = self.initial_depth
                p = [rows[0][0] / fx * d, rows[0][1] / fy * d, d]
        use_prev = p_prev is not None and self.beta2 > 0.0
        beta = self.beta2 if use_prev else 0.0
        ppx, ppy, ppz = (float(v) for v in p_prev) if use_prev else p
        px, py, pz = p
        ks = self.loss_scale_px
        ks2 = ks * ks
        huber, cauchy = self.loss == "huber", self.loss == "cauchy"
        fx2, fy2 = fx * fx, fy * fy
        tol2 = self.tolerance * self.tolerance
        converged = False
        it = 0
        for it in range(1, self.max_iterations + 1):  # noqa: B007 - reported below
            if zmin + pz <= 1e-9:
                break
            s0 = sx = sy = sxx = syy = t0 = t1 = tx = ty = 0.0
            for du, dv, x, y, z in rows:
                iz = 1.0 / (z + pz)
                xs, ys = (x + px) * iz, (y + py) * iz  # normalised image coordinates
                eu, ev = fx * xs - du, fy * ys - dv  # residual [px]
                # wi = IRLS weight of the robust loss on the landmark's pixel distance, / z
                if huber:
                    r2 = eu * eu + ev * ev
                    wi = iz if r2 <= ks2 else iz * ks / math.sqrt(r2)
                elif cauchy:
                    wi = iz / (1.0 + (eu * eu + ev * ev) / ks2)
                else:
                    wi = iz
                wi2 = wi * iz
                wx, wy = wi2 * xs, wi2 * ys
                s0 += wi2
                sx += wx
                sy += wy
                sxx += wx * xs
                syy += wy * ys
                weu, wev = wi * eu, wi * ev
                t0 += weu
                t1 += wev
                tx += weu * xs
                ty += wev * ys
            h00, h11 = fx2 * s0 + beta, fy2 * s0 + beta
            h02, h12 = -fx2 * sx, -fy2 * sy
            h22 = fx2 * sxx + fy2 * syy + beta
            g0 = fx * t0 + beta * (px - ppx)
            g1 = fy * t1 + beta * (py - ppy)
            g2 = -(fx * tx + fy * ty) + beta * (pz - ppz)
            # closed-form solve of [[h00, 0, h02], [0, h11, h12], [h02, h12, h22]] dp = -g
            s22 = h22 - h02 * h02 / h00 - h12 * h12 / h11
            if not s22 > 0.0:
                break
            dz = -(g2 - h02 * g0 / h00 - h12 * g1 / h11) / s22
            dx, dy = -(g0 + h02 * dz) / h00, -(g1 + h12 * dz) / h11
            px, py, pz = px + dx, py + dy, pz + dz
            if dx * dx + dy * dy + dz * dz < tol2:
                converged = True
                break
        rms = None if zmin + pz > 1e-9 else float("inf")
        return WristSolution(np.array([px, py, pz]), it, converged, rows, focal, rms, zmin)

    # ------------------------------------------------------------------ the stage
    def estimate(self, frame: HandFrame) -> WristPose:
        """WristPose (camera frame) for one frame; `valid=False` (holding the last valid pose
        values, never NaN) for a degenerate palm, a solution behind the camera or a diverged
        solve, with the reason in `last_error`."""
        if not isinstance(frame, HandFrame):
            raise ValueError(f"estimate() takes a HandFrame, got {type(frame).__name__}")
        k = self.intrinsics
        if tuple(frame.image_size) != (k.width, k.height):
            raise ValueError(
                f"frame image_size {frame.image_size} differs from the intrinsics' "
                f"{(k.width, k.height)}: rescale the intrinsics to the detector's image size"
            )
        self.num_frames += 1
        self.last_error = None
        l3 = frame.landmarks_3d.tolist()  # HandFrame guarantees shapes and finiteness
        try:
            rot = _palm_rotation(l3, frame.handedness == "left")
        except ValueError as exc:
            return self._invalid(str(exc))
        l2 = frame.landmarks_2d.tolist()
        self.last_refit = None
        if self.refit is not None:
            l3, rot_refit = self._refit(frame, l2, l3, rot)
            if self.refit_rotation:
                rot = rot_refit
        sol = self._solve(l2, l3, self._prev_position)
        self.last_solution = sol
        p = sol.position
        px, py, pz = p.tolist()
        if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
            return self._invalid("the wrist solve diverged (non-finite result)")
        if sol._zmin + pz <= self.min_depth:
            return self._invalid(
                f"solution behind or too close to the camera (wrist depth {pz:.3f} m); the 2D "
                "and 3D landmarks are inconsistent"
            )
        # in front of the camera with finite inputs: the reprojection error is finite too;
        # p and rot are fresh finite arrays (checked above / by construction of the rotation)
        self._prev_position = p
        self._prev_rotation = rot
        return WristPose._from_checked(p, rot, True)

    def _refit(self, frame: HandFrame, l2: list, l3: list, rot: NDArray) -> tuple[list, NDArray]:
        """(landmarks_3d, rotation) of the refitted hand; the detector's own when the refit
        cannot start (Eq. 2 on the detector's 3D behind the camera) or fails (counted)."""
        if self.refit is None:
            return l3, rot
        start = self._solve(l2, l3, self._prev_position)
        if not start._zmin + float(start.position[2]) > self.min_depth:
            return l3, rot
        prev = self._prev_refit if frame.handedness == self._prev_hand else None
        res = self.refit.fit(frame, rot, start.position, previous=prev)
        if not (math.isfinite(res.rms_px) and np.isfinite(res.landmarks_3d).all()):
            self.num_refit_failures += 1
            self._prev_refit = None
            return l3, rot
        self.last_refit = self._prev_refit = res
        self._prev_hand = frame.handedness
        return res.landmarks_3d.tolist(), res.rotation

    def _invalid(self, reason: str) -> WristPose:
        self.num_invalid += 1
        self.last_error = reason
        pos = self._prev_position
        if pos is None:
            pos = np.array([0.0, 0.0, self.initial_depth])
        rot = self._prev_rotation if self._prev_rotation is not None else np.eye(3)
        return WristPose(pos, rot, valid=False)


def matching_error(
    landmarks_2d: NDArray,
    landmarks_3d: NDArray,
    position: NDArray,
    intrinsics: CameraIntrinsics,
) -> float:
    """Paper Eq. 5: sum_i ||u_i - pi(v_i + p)|| / sum_i ||u_i|| (dimensionless)."""
    proj = intrinsics.project(np.asarray(landmarks_3d) + np.asarray(position))
    u = np.asarray(landmarks_2d)
    return float(np.linalg.norm(u - proj, axis=1).sum() / np.linalg.norm(u, axis=1).sum())
