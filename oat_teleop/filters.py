"""Low-pass filters for pose streams: the One Euro filter (Casiez et al., CHI 2012).

A first-order low-pass whose cutoff rises with the signal's speed: `min_cutoff` [Hz] sets the
jitter suppression at rest, `beta` [1/(unit/s)] how fast the cutoff opens when the signal moves
(less lag during fast motion), `d_cutoff` [Hz] the smoothing of the speed estimate.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from mink.lie import SO3
from numpy.typing import NDArray


def _alpha(cutoff_hz: float, dt: float) -> float:
    tau = 1.0 / (2.0 * math.pi * cutoff_hz)
    return 1.0 / (1.0 + tau / dt)


@dataclass(frozen=True)
class OneEuroConfig:
    """min_cutoff [Hz], beta [s/unit], d_cutoff [Hz]; see the module docstring."""

    min_cutoff: float = 1.5
    beta: float = 5.0
    d_cutoff: float = 1.0

    def __post_init__(self) -> None:
        if not (self.min_cutoff > 0 and self.beta >= 0 and self.d_cutoff > 0):
            raise ValueError(
                f"need min_cutoff > 0, beta >= 0, d_cutoff > 0; got {self.min_cutoff}, "
                f"{self.beta}, {self.d_cutoff}"
            )

    def to_dict(self) -> dict:
        return asdict(self)


class OneEuroFilter:
    """One Euro filter of a vector signal: `filter(x (n,), t [s]) -> (n,)`."""

    def __init__(self, config: OneEuroConfig | None = None) -> None:
        self.config = config or OneEuroConfig()
        self.reset()

    def reset(self) -> None:
        self._x: NDArray | None = None
        self._dx: NDArray | None = None
        self._t: float | None = None

    def __call__(self, x: NDArray, t: float) -> NDArray:
        x = np.asarray(x, dtype=np.float64)
        if not np.all(np.isfinite(x)):
            raise ValueError("OneEuroFilter input contains NaN or inf")
        if self._x is None or self._t is None or t < self._t or x.shape != self._x.shape:
            # first sample, or time went backwards: restart at x
            self._x, self._dx, self._t = x.copy(), np.zeros_like(x), float(t)
            return self._x.copy()
        if t == self._t:  # a repeated timestamp carries no new information
            return self._x.copy()
        c = self.config
        dt = t - self._t
        dx = (x - self._x) / dt
        a_d = _alpha(c.d_cutoff, dt)
        self._dx = a_d * dx + (1.0 - a_d) * self._dx
        cutoff = c.min_cutoff + c.beta * float(np.linalg.norm(self._dx))
        a = _alpha(cutoff, dt)
        self._x = a * x + (1.0 - a) * self._x
        self._t = float(t)
        return self._x.copy()


#: defaults for rotations: beta in s/rad (angular rates of ~1 rad/s, noise of several deg/frame)
ROTATION_ONE_EURO = OneEuroConfig(min_cutoff=1.0, beta=0.3, d_cutoff=1.0)


class RotationOneEuroFilter:
    """One Euro filter on SO(3): the update is taken in the tangent space of the current
    estimate, R_f <- R_f exp(a * log(R_f^T R)), with the speed measured as angular rate."""

    def __init__(self, config: OneEuroConfig | None = None) -> None:
        self.config = config or ROTATION_ONE_EURO
        self.reset()

    def reset(self) -> None:
        self._r: SO3 | None = None
        self._w = 0.0
        self._t: float | None = None

    def __call__(self, rotation: NDArray, t: float) -> NDArray:
        r = SO3.from_matrix(np.asarray(rotation, dtype=np.float64))
        if self._r is None or self._t is None or t < self._t:
            self._r, self._w, self._t = r, 0.0, float(t)
            return self._r.as_matrix()
        if t == self._t:
            return self._r.as_matrix()
        c = self.config
        dt = t - self._t
        delta = (self._r.inverse() @ r).log()  # (3,) [rad]
        w = float(np.linalg.norm(delta)) / dt
        a_d = _alpha(c.d_cutoff, dt)
        self._w = a_d * w + (1.0 - a_d) * self._w
        a = _alpha(c.min_cutoff + c.beta * self._w, dt)
        self._r = self._r @ SO3.exp(a * delta)
        self._t = float(t)
        return self._r.as_matrix()
