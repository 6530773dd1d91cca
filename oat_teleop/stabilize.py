"""Grasp stabilization, paper Sec. III-C (Eq. 3-4): hold the wrist while the fingers move.

Closing or opening the hand moves the palm (its arch folds) and changes the landmark errors,
so the estimated wrist drifts exactly when the robot should stay still. A bias absorbs the wrist
motion during significant hand-pose changes:

    p_bias <- p_bias + 1[holding] (p_t - p_{t-1})          (Eq. 3; rotation: R_bias on SO(3))
    output  = p_t - p_bias,   R_bias^T R_t

psi_t ("a significant hand-pose change") is the RMS speed of the hand signal over a short window:
fingertip/joint landmarks in the palm frame [m/s] (default; independent of wrist motion) or the
retargeted robot q [rad/s]. The debounce counter of Eq. 4 (default 10 frames) decides when a
hold ends or starts:

- mode "hold_on_change" (default): a hold starts at the first frame psi fires (wrist motion since
  the start of the detection window is taken back too: "the wrist pose prior to the change") and
  ends only after the hand was static for more than `debounce_frames` frames. Noise can cause a
  brief hold, never a drift.
- mode "paper": Eq. 4 literally: the bias is updated once psi has fired for more than
  `debounce_frames` consecutive frames; the motion since the change began is then removed at
  once (the command jumps back to the pre-change pose) and absorbed until psi stops.

Free wrist motion (psi quiet) passes unchanged, with the bias accumulated so far as an offset. A
wrist moving faster than `max_hold_speed` (0.25 m/s) is never held: grasp-induced drift is slower
(up to ~0.2 m/s measured, see `StabilizerConfig`), and a false psi during a reach (or lifting
right after closing) must not swallow the reach.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray

from oat_teleop.types import WristPose

StabilizerMode = Literal["hold_on_change", "paper"]
HandSignal = Literal["landmarks", "q"]
#: landmarks whose palm-frame motion measures finger articulation (PIP, DIP, tips)
ARTICULATION_LANDMARKS = (2, 3, 4, 6, 7, 8, 10, 11, 12, 14, 15, 16, 18, 19, 20)


@dataclass(frozen=True)
class StabilizerConfig:
    """threshold: psi speed [m/s for landmarks, rad/s for q]; debounce_frames: Eq. 4's count;
    window_frames: frames over which the speed is measured (noise vs. reaction);
    anchor_frames: outputs averaged into the held pose when a hold starts;
    max_hold_speed: [m/s] wrist speed above which a hold ends (grasp-induced drift is slower; a
    faster wrist motion is intended and must not be absorbed). Measured through the pipeline
    (One Euro filtered, 5-frame window) for the synthetic hand closing at rest with the mild
    detector errors, 40 closures: drift peaks p90 0.10 / 0.14 m/s, max 0.12 / 0.19 m/s (focal
    guess / exact); 0.1 m/s, the earlier value, ended 12 / 38 % of those holds mid-drift."""

    threshold: float = 0.08
    debounce_frames: int = 10
    window_frames: int = 5
    anchor_frames: int = 3
    max_hold_speed: float = 0.25
    signal: HandSignal = "landmarks"
    mode: StabilizerMode = "hold_on_change"
    rotation: bool = True

    def __post_init__(self) -> None:
        if self.signal not in ("landmarks", "q"):
            raise ValueError(f"signal must be 'landmarks' or 'q', got {self.signal!r}")
        if self.mode not in ("hold_on_change", "paper"):
            raise ValueError(f"mode must be 'hold_on_change' or 'paper', got {self.mode!r}")
        if not (
            self.threshold > 0
            and self.debounce_frames >= 0
            and self.window_frames >= 1
            and self.anchor_frames >= 1
            and self.max_hold_speed > 0
        ):
            raise ValueError(
                "need threshold > 0, debounce_frames >= 0, window_frames >= 1; got "
                f"{self.threshold}, {self.debounce_frames}, {self.window_frames}"
            )

    def to_dict(self) -> dict:
        return asdict(self)


class GraspStabilizer:
    """`stabilize(wrist, hand_signal, t) -> WristPose` (camera frame, bias removed).

    hand_signal: (21, 3) landmarks in the palm frame [m] (signal "landmarks") or (n,) robot q.
    """

    def __init__(self, config: StabilizerConfig | None = None) -> None:
        self.config = config or StabilizerConfig()
        self.reset()

    def reset(self) -> None:
        c = self.config
        n = c.window_frames + c.debounce_frames + 2
        self._signals: deque[tuple[float, NDArray]] = deque(maxlen=c.window_frames + 1)
        self._poses: deque[tuple[NDArray, SO3]] = deque(maxlen=n)
        self._times: deque[float] = deque(maxlen=n)
        self.wrist_speed = 0.0
        self._outputs: deque[tuple[NDArray, SO3]] = deque(maxlen=n + c.anchor_frames)
        self.bias_position = np.zeros(3)
        self._bias_rot = SO3.identity()
        self.holding = False
        self.psi = False
        self.speed = 0.0
        self._static = c.debounce_frames + 1  # frames since psi last fired
        self._moving = 0  # consecutive frames psi fired

    def _hand_speed(self, signal: NDArray, t: float) -> float:
        s = np.asarray(signal, dtype=np.float64)
        if self.config.signal == "landmarks":
            if s.shape != (21, 3):
                raise ValueError(f"landmark hand signal must be (21, 3), got {s.shape}")
            s = s[list(ARTICULATION_LANDMARKS)]
        s = s.reshape(-1, s.shape[-1]) if s.ndim > 1 else s.reshape(-1, 1)
        if not np.all(np.isfinite(s)):
            raise ValueError("hand signal contains NaN or inf")
        if self._signals and self._signals[-1][1].shape != s.shape:
            self._signals.clear()
        self._signals.append((float(t), s))
        if len(self._signals) < self._signals.maxlen:
            return 0.0  # speed over a full window only (a 1-frame difference is mostly noise)
        t0, s0 = self._signals[0]
        dt = float(t) - t0
        if dt <= 0:
            return 0.0
        d = s - s0  # (k, dim) displacement over the window
        return float(np.sqrt((d * d).sum(axis=1).mean())) / dt

    def _wrist_speed(self, p: NDArray, t: float) -> float:
        """[m/s] raw wrist speed over the detection window (0 until the window is full)."""
        w = self.config.window_frames
        if len(self._poses) < w:
            return 0.0
        dt = float(t) - self._times[-w]
        return float(np.linalg.norm(p - self._poses[-w][0])) / dt if dt > 0 else 0.0

    def stabilize(self, wrist: WristPose, hand_signal: NDArray, t: float) -> WristPose:
        c = self.config
        p = np.asarray(wrist.position, dtype=np.float64)
        r = SO3.from_matrix(wrist.rotation)
        self.speed = self._hand_speed(hand_signal, t)
        self.psi = self.speed > c.threshold
        if self.psi:
            self._static = 0
            self._moving += 1
        else:
            self._static += 1
            self._moving = 0
        if c.mode == "hold_on_change":
            want = self._static <= c.debounce_frames
            lookback = c.window_frames  # the change began about a window ago
        else:
            want = self._moving > c.debounce_frames
            lookback = self._moving + c.window_frames - 1
        self.wrist_speed = self._wrist_speed(p, t)
        if want and self.wrist_speed > c.max_hold_speed:
            # the wrist moves faster than grasp-induced drift does: an intended motion that
            # happens to coincide with finger motion (or a false psi); let it through
            want = False
            self._static = c.debounce_frames + 1
            self._moving = 0
        if self._poses:
            if want and not self.holding:
                # start holding at the output prior to the change (averaged over a few frames,
                # so the held pose is not one noisy sample): the motion since then is taken back
                k = min(lookback, len(self._outputs))
                before = list(self._outputs)[: len(self._outputs) - k + 1][-c.anchor_frames :]
                p_hold = np.mean([q for q, _ in before], axis=0)
                r0 = before[-1][1]
                r_hold = r0 @ SO3.exp(np.mean([(r0.inverse() @ q).log() for _, q in before], 0))
                self.bias_position = p - p_hold
                if c.rotation:
                    self._bias_rot = r @ r_hold.inverse()
            elif want:  # Eq. 3: the bias absorbs this frame's wrist motion
                pa, ra = self._poses[-1]
                self.bias_position = self.bias_position + (p - pa)
                if c.rotation:  # world-frame increment R R_prev^T, accumulated on the left
                    self._bias_rot = (r @ ra.inverse()) @ self._bias_rot
        self.holding = want
        self._poses.append((p.copy(), r))
        self._times.append(float(t))
        out_so3 = self._bias_rot.inverse() @ r if c.rotation else r
        out_p = p - self.bias_position
        self._outputs.append((out_p, out_so3))
        return WristPose(out_p, out_so3.as_matrix(), valid=wrist.valid)

    def settings(self) -> dict:
        return self.config.to_dict()
