"""A 2D-consistent 3D hand: refit the detector's 3D hand to its own 2D landmarks (issue 13).

MediaPipe's 2D landmarks are good (a few px); its metric 3D hand is not: its global rotation
is off by ~13 deg (median) and its shape by ~15 mm rms, worst for palms tilted out of the
image plane, and Eq. 2 turns those errors into depth errors. Here the operator's articulated
hand (`oat_teleop.hand_model`: a rigid palm and 15 finger bones of fixed lengths, scaled to the
operator's hand) is fitted to the 2D landmarks in perspective, with the detector's 3D as the
prior:

    min_{R, p, d_1..d_15}  sum_j rho(|| pi(p + R L_j(d)) - u_j || / s_px)
                         + sum_m || d_m - d_m^det ||^2 / s_dir^2
                         + || log(R R_det^T) ||^2 / s_rot^2

R (3, 3) is camera_R_hand, p [m] the wrist, d_m the unit direction of bone m in the hand frame
(a ball joint: 2 DOF each), L_j(d) the landmark's position in the hand frame (palm point plus the
bones before it, each its fixed length times its direction), u_j the detector's pixels,
d^det / R_det the detector's bone directions and palm rotation, rho the Huber loss. Because the
bone lengths are metric, the hand's image size fixes its depth, and the palm rotation is the
one the image shows instead of the detector's guess. 36 unknowns, 90 residual rows, solved by a
few Levenberg-Marquardt steps on dense normal equations (vectorised numpy, ~0.5 ms).

A wrong operator size scales the depth (a hand 5 % bigger than assumed is placed 5 % too
close): measure it once (`HandShape.from_model(scale=...)`, hand length wrist to middle-finger
tip / `MODEL_HAND_LENGTH_M`; `collect --hand-length`) where metric depth matters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from oat_teleop.hand_model import BONE_CHILD, BONE_PARENT, HandModel, HandPose
from oat_teleop.types import FINGERS, CameraIntrinsics, Handedness, HandFrame

MODEL_HAND_LENGTH_M = 0.187  # the hand model at scale 1, wrist to middle-finger tip (flat)
_CHILD = np.array(BONE_CHILD)  # (15,)
_PARENT = np.array(BONE_PARENT)  # (15,)
# chain matrix: _CHAIN[j, m] = 1 when bone m lies between the palm and landmark j
_CHAIN = np.zeros((21, 15))
for _m, _c in enumerate(_CHILD):
    _CHAIN[_c, _m] = 1.0
    _p = _PARENT[_m]
    while _p in _CHILD:
        _k = int(np.flatnonzero(_p == _CHILD)[0])
        _CHAIN[_c, _k] = 1.0
        _p = _PARENT[_k]


@dataclass(frozen=True)
class HandShape:
    """The operator's hand: palm points (21, 3) [m] in the hand frame (for each landmark the
    base of its finger, 1, 5, 9, 13 or 17; the wrist at the origin) and the 15 bone lengths
    [m]."""

    palm: NDArray
    bones: NDArray
    handedness: Handedness

    @classmethod
    def from_model(cls, scale: float = 1.0, handedness: Handedness = "right") -> HandShape:
        """The project's hand model at `scale` (1 = adult average, `MODEL_HAND_LENGTH_M` from
        the wrist to the middle-finger tip)."""
        if not (math.isfinite(scale) and 0.3 < scale < 3.0):
            raise ValueError(f"hand scale must be in (0.3, 3), got {scale}")
        kp = HandModel(handedness).local_keypoints(HandPose(scale=scale))
        palm = np.zeros((21, 3))
        for f in FINGERS.values():
            palm[list(f)] = kp[f[0]]  # every landmark of a finger starts from its base
        bones = np.linalg.norm(kp[_CHILD] - kp[_PARENT], axis=1)
        return cls(palm, bones, handedness)

    def mirrored(self) -> HandShape:
        """The same hand of the other side (hand-frame y mirrored)."""
        palm = self.palm * np.array([1.0, -1.0, 1.0])
        other: Handedness = "left" if self.handedness == "right" else "right"
        return HandShape(palm, self.bones.copy(), other)

    def local_points(self, directions: NDArray) -> NDArray:
        """(21, 3) [m] hand-frame landmarks for (15, 3) unit bone directions."""
        return self.palm + _CHAIN @ (self.bones[:, None] * directions)


@dataclass(frozen=True)
class RefitResult:
    """landmarks_3d (21, 3) [m]: the refitted hand, wrist-relative, camera axes; rotation
    (3, 3) camera_R_hand; position (3,) [m] the wrist; rms_px: rms reprojection error;
    iterations: LM steps taken."""

    landmarks_3d: NDArray
    rotation: NDArray
    position: NDArray
    rms_px: float
    iterations: int
    directions: NDArray  # (15, 3) unit bone directions in the hand frame


def _rotvec_to_matrix(w: NDArray) -> NDArray:
    th = math.sqrt(float(w @ w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + (math.sin(th) / th) * k + ((1.0 - math.cos(th)) / (th * th)) * (k @ k)


def _matrix_to_rotvec(r: NDArray) -> NDArray:
    c = max(-1.0, min(1.0, (float(np.trace(r)) - 1.0) * 0.5))
    th = math.acos(c)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if th < 1e-6:
        return 0.5 * v
    if th > math.pi - 1e-4:  # near pi: from the symmetric part
        b = (r + np.eye(3)) * 0.5
        axis = np.sqrt(np.maximum(np.diag(b), 0.0))
        axis[1] = math.copysign(axis[1], b[0, 1]) if axis[0] > 0 else axis[1]
        axis[2] = math.copysign(axis[2], b[0, 2] if axis[0] > 0 else b[1, 2])
        return th * axis / max(np.linalg.norm(axis), 1e-12)
    return (th / (2.0 * math.sin(th))) * v


_EX = np.array([[1.0, 0.0, 0.0]])
_EY = np.array([[0.0, 1.0, 0.0]])


def _tangents(d: NDArray) -> NDArray:
    """(15, 2, 3) orthonormal tangent bases of the unit vectors d (15, 3)."""
    helper = np.where(np.abs(d[:, :1]) < 0.9, _EX, _EY)
    t1 = _unit(_cross(d, helper))
    return np.stack([t1, _cross(d, t1)], axis=1)


class HandRefit:
    """Fit the operator's articulated hand to a frame's 2D landmarks (module docstring).

    Args:
        intrinsics: the camera.
        shape: the operator's right hand (`HandShape.from_model(scale)`); mirrored for a left
            hand frame.
        pixel_sigma: 2D residual scale as a fraction of the hand's extent in the image (the
            detector works on a resized hand crop, so its pixel error scales with the hand).
        direction_sigma: prior std of each bone direction [rad-like, on unit vectors].
        rotation_sigma: prior std of the global rotation [rad].
        temporal_sigma: prior std [rad] of the change of the rotation and of each bone
            direction from the previous frame's refit (`fit(..., previous=)`): the refit's
            analogue of Eq. 2's velocity term, against frame-to-frame 2D jitter.
        huber: Huber threshold in units of the residual scale.
        max_iterations / tolerance: LM steps, and the step size [rad / m] that stops them.
        rigid_iterations: the first steps move only the rigid hand (rotation, position), so
            that the bones do not absorb the detector's global rotation error.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        shape: HandShape | None = None,
        pixel_sigma: float = 0.02,
        direction_sigma: float = 0.2,
        rotation_sigma: float = 0.25,
        temporal_sigma: float = 0.05,
        huber: float = 2.0,
        max_iterations: int = 3,
        rigid_iterations: int = 1,
        tolerance: float = 1e-4,
    ) -> None:
        if not isinstance(intrinsics, CameraIntrinsics):
            raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(intrinsics)}")
        sigmas = (pixel_sigma, direction_sigma, rotation_sigma, temporal_sigma, huber)
        if min(sigmas) <= 0 or max_iterations < 1:
            raise ValueError(
                "need pixel_sigma, direction_sigma, rotation_sigma, temporal_sigma, huber > 0 "
                f"and max_iterations >= 1; got {sigmas}, {max_iterations}"
            )
        self.intrinsics = intrinsics
        shape = shape or HandShape.from_model()
        right = shape if shape.handedness == "right" else shape.mirrored()
        self._shapes = {"right": right, "left": right.mirrored()}
        self.pixel_sigma = float(pixel_sigma)
        self.direction_sigma = float(direction_sigma)
        self.rotation_sigma = float(rotation_sigma)
        self.temporal_sigma = float(temporal_sigma)
        self.huber = float(huber)
        self.max_iterations = int(max_iterations)
        self.rigid_iterations = int(rigid_iterations)
        self.tolerance = float(tolerance)

    @property
    def shape(self) -> HandShape:
        return self._shapes["right"]

    def settings(self) -> dict:
        return {
            "hand_length_m": float(self.shape.local_points(_flat_directions(self.shape))[12, 0]),
            "pixel_sigma": self.pixel_sigma,
            "direction_sigma": self.direction_sigma,
            "rotation_sigma": self.rotation_sigma,
            "temporal_sigma": self.temporal_sigma,
            "huber": self.huber,
            "max_iterations": self.max_iterations,
        }

    def fit(
        self,
        frame: HandFrame,
        prior_rotation: NDArray,
        initial_position: NDArray,
        previous: RefitResult | None = None,
    ) -> RefitResult:
        """Refit one frame. prior_rotation: camera_R_hand of the detector's 3D (palm plane);
        initial_position [m]: a start for the wrist (Eq. 2 on the detector's 3D); previous:
        the last frame's refit of the same hand (start and temporal prior), or None."""
        shape = self._shapes[frame.handedness]
        k = self.intrinsics
        fx, fy, cx, cy = k.fx, k.fy, k.cx, k.cy
        u = frame.landmarks_2d  # (21, 2)
        r_det = np.asarray(prior_rotation, dtype=np.float64)
        v = frame.landmarks_3d @ r_det  # the detector's hand in its own palm frame (21, 3)
        bone = v[_CHILD] - v[_PARENT]
        n = np.sqrt((bone * bone).sum(1))[:, None]
        d_det = np.where(n > 1e-9, bone / np.maximum(n, 1e-12), [[1.0, 0.0, 0.0]])  # (15, 3)
        extent = float(np.ptp(u, axis=0).max())
        s_px = max(self.pixel_sigma * extent, 1e-6)
        wd2 = (s_px / self.direction_sigma) ** 2  # prior weights relative to the pixel term
        wr2 = (s_px / self.rotation_sigma) ** 2
        wt2 = (s_px / self.temporal_sigma) ** 2 if previous is not None else 0.0
        hk = self.huber * s_px

        p = np.asarray(initial_position, dtype=np.float64)
        if previous is not None:
            r_prev, d_prev = previous.rotation, previous.directions
            r, d = r_prev, d_prev
        else:
            r_prev, d_prev = r_det, d_det
            r, d = r_det, d_det
        cl = _CHAIN[:, None, :, None] * shape.bones[None, None, :, None]  # (21, 1, 15, 1)
        prior_diag = np.concatenate([np.full(3, wr2 + wt2), np.zeros(3), np.full(30, wd2 + wt2)])
        eye36 = np.eye(36, dtype=bool)
        best: tuple | None = None  # (cost, r, p, d) of the last accepted iterate
        lam = 1e-4
        it = 0
        for it in range(1, self.max_iterations + 1):  # noqa: B007 - reported below
            q = (shape.palm + _CHAIN @ (shape.bones[:, None] * d)) @ r.T  # wrist-relative
            pc = q + p
            z = pc[:, 2]
            if z.min() <= 1e-3:
                break
            iz = 1.0 / z
            xs, ys = pc[:, 0] * iz, pc[:, 1] * iz
            e = np.empty((21, 2))
            e[:, 0] = fx * xs + cx - u[:, 0]
            e[:, 1] = fy * ys + cy - u[:, 1]
            dist2 = (e * e).sum(1)
            wt = np.minimum(1.0, hk / np.sqrt(np.maximum(dist2, 1e-24)))  # Huber IRLS weights
            rot_res = _matrix_to_rotvec(r @ r_det.T)
            dd = d - d_det
            cost = float(wt @ dist2) + wd2 * float((dd * dd).sum()) + wr2 * float(rot_res @ rot_res)
            if wt2 > 0.0:
                rot_t = _matrix_to_rotvec(r @ r_prev.T)
                dt = d - d_prev
                cost += wt2 * (float((dt * dt).sum()) + float(rot_t @ rot_t))
            if best is not None and cost > best[0]:
                # the last step made it worse: back to the best iterate, more damping
                _, r, p, d = best
                lam *= 10.0
                best = None
                continue
            best = (cost, r, p, d)
            # projection Jacobian rows (21, 2, 3)
            a = np.zeros((21, 2, 3))
            a[:, 0, 0] = fx * iz
            a[:, 0, 2] = -fx * xs * iz
            a[:, 1, 1] = fy * iz
            a[:, 1, 2] = -fy * ys * iz
            # d pc / d omega = -[q]x for r <- exp(omega) r, so a . (omega x q) = omega . (q x a)
            qb = q[:, None, :]
            j_rot = _cross(qb, a)  # (21, 2, 3)
            tang = _tangents(d)  # (15, 2, 3), hand frame
            j_dir = np.einsum("jab,mkb->jamk", a, tang @ r.T) * cl  # (21, 2, 15, 2)
            jac = np.concatenate([j_rot, a, j_dir.reshape(21, 2, 30)], axis=2).reshape(42, 36)
            sw = np.sqrt(np.repeat(wt, 2))
            jac *= sw[:, None]
            res = e.reshape(42) * sw
            h = jac.T @ jac
            g = jac.T @ res
            g[0:3] += wr2 * rot_res
            g[6:] += wd2 * np.einsum("mka,ma->mk", tang, dd).reshape(30)
            if wt2 > 0.0:
                g[0:3] += wt2 * rot_t
                g[6:] += wt2 * np.einsum("mka,ma->mk", tang, dt).reshape(30)
            hd = h[eye36] + prior_diag
            h[eye36] = hd * (1.0 + lam)
            try:
                if it <= self.rigid_iterations:  # the rigid hand first: only rotation, position
                    step = np.zeros(36)
                    step[:6] = -np.linalg.solve(h[:6, :6], g[:6])
                else:
                    step = -np.linalg.solve(h, g)
            except np.linalg.LinAlgError:
                break
            r = _rotvec_to_matrix(step[0:3]) @ r
            p = p + step[3:6]
            d = _unit(d + np.einsum("mk,mka->ma", step[6:].reshape(15, 2), tang))
            lam = max(lam * 0.3, 1e-7)
            if float(np.abs(step).max()) < self.tolerance and it > self.rigid_iterations:
                break
        q = (shape.palm + _CHAIN @ (shape.bones[:, None] * d)) @ r.T
        pc = q + p
        if pc[:, 2].min() > 1e-3:
            proj = pc[:, :2] / pc[:, 2:3] * [fx, fy] + [cx, cy]
            rms = float(np.sqrt(((proj - u) ** 2).sum(1).mean()))
        else:
            rms = math.inf
        return RefitResult(q, r, p, rms, it, d)


def _unit(v: NDArray) -> NDArray:
    return v / np.sqrt((v * v).sum(-1))[..., None]


def _cross(a: NDArray, b: NDArray) -> NDArray:
    """Cross product over the last axis (broadcasting), without np.cross's overhead."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _flat_directions(shape: HandShape) -> NDArray:
    kp = HandModel(shape.handedness).local_keypoints(HandPose())
    b = kp[_CHILD] - kp[_PARENT]
    return b / np.linalg.norm(b, axis=1, keepdims=True)
