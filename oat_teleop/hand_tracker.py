"""Two hands from one camera: keep each detected hand assigned to the same slot (its arm).

MediaPipe (`num_hands=2`) reports up to two hands per image, each with a handedness label
and a score, in no fixed order. The label is mostly right but not always: it can flip for a
few frames, and both hands can get the same label, most often when the hands cross or
overlap. Assigning by label alone then swaps the arms for those frames, which makes both
robots jump. `HandTracker` assigns the detections of each frame to the two slots ("left",
"right": the operator's anatomical hands) by the cheapest of the possible assignments, the
cost of a hand in a slot being

    label cost  (w_label * score when the label names the other hand, else 0)
  + motion cost (distance of its wrist from the slot's predicted wrist position, in units of
                 `motion_scale` x the hand's size in the image, capped at `max_motion_cost`;
                 the cap for a slot with no live track)

with a constant-velocity prediction per slot, so that hands moving through each other keep
their slots. Motion outweighs the label wherever the prediction tells the hands apart (a
wrist a tenth of a hand from its prediction costs as much as a wrong label); the label
decides where motion cannot (no track, or both predictions far off). A free slot costs the
cap: with one hand in view (the other lowered out of it) the hand's own track can only keep
it in its slot, never push it into the free one when it speeds up or turns, and a wrong label
does not move it there either unless its prediction is off by the cap.

A slot that sees no hand for a frame keeps its track (and prediction) for
`max_missed` frames; after that it is free again and the label alone decides. Detections
whose landmarks nearly coincide are one hand reported twice (the better score is kept). The
reported frames carry the slot's handedness (corrected when the label was wrong).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import permutations

import numpy as np
from numpy.typing import NDArray

from oat_teleop.types import INDEX, MIDDLE, PINKY, WRIST, Handedness, HandFrame

SLOTS: tuple[Handedness, Handedness] = ("left", "right")


@dataclass(frozen=True)
class TrackerConfig:
    """Settings of `HandTracker`.

    Attributes:
        w_label: cost of a detection whose label names the other hand, times its score.
        motion_scale: the wrist distance from the prediction, in hand sizes, that costs 1.
        max_motion_cost: cap of the motion cost; beyond it motion says nothing.
        max_missed: frames a slot keeps its track without a detection.
        duplicate_distance: detections whose landmarks are closer than this on average (hand
            sizes) are one hand.
        velocity_smoothing: weight of the newest wrist displacement in the velocity estimate.
    """

    w_label: float = 1.0
    motion_scale: float = 0.1
    max_motion_cost: float = 3.0
    max_missed: int = 10
    duplicate_distance: float = 0.1
    velocity_smoothing: float = 0.6

    def __post_init__(self) -> None:
        if self.w_label < 0 or self.max_motion_cost <= 0 or self.motion_scale <= 0:
            raise ValueError("w_label must be >= 0, motion_scale and max_motion_cost > 0")
        if self.max_missed < 0:
            raise ValueError(f"max_missed must be >= 0, got {self.max_missed}")
        if not 0.0 < self.velocity_smoothing <= 1.0:
            raise ValueError("velocity_smoothing must be in (0, 1]")


def hand_size(frame: HandFrame) -> float:
    """The hand's size in the image [px]: wrist to the middle MCP plus index to pinky MCP."""
    p = frame.landmarks_2d
    return float(
        np.linalg.norm(p[MIDDLE[0]] - p[WRIST]) + np.linalg.norm(p[INDEX[0]] - p[PINKY[0]])
    )


@dataclass
class _Track:
    position: NDArray  # wrist (2,) [px] at the last detection
    velocity: NDArray  # [px / frame]
    size: float  # hand size [px]
    missed: int = 0

    def predicted(self) -> NDArray:
        return self.position + self.velocity * (self.missed + 1)


class HandTracker:
    """Assigns each frame's hand detections to the slots "left" and "right" (see above)."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self.reset()

    def reset(self) -> None:
        self._tracks: dict[str, _Track | None] = dict.fromkeys(SLOTS)
        self.relabelled = 0  # detections whose label the tracker corrected

    def _cost(self, frame: HandFrame, slot: str) -> float:
        c = self.config
        cost = c.w_label * frame.score if frame.handedness != slot else 0.0
        track = self._tracks[slot]
        if track is None:  # nothing says the hand belongs to a free slot: the most motion costs
            return cost + c.max_motion_cost
        d = np.linalg.norm(frame.landmarks_2d[WRIST] - track.predicted())
        return cost + min(float(d) / (c.motion_scale * max(track.size, 1.0)), c.max_motion_cost)

    def _dedupe(self, frames: list[HandFrame]) -> list[HandFrame]:
        out: list[HandFrame] = []
        for f in sorted(frames, key=lambda f: -f.score):
            limit = self.config.duplicate_distance * max(hand_size(f), 1.0)
            if all(
                np.linalg.norm(f.landmarks_2d - g.landmarks_2d, axis=1).mean() > limit for g in out
            ):
                out.append(f)
        return out[: len(SLOTS)]

    def update(self, detections: list[HandFrame]) -> dict[str, HandFrame | None]:
        """This frame's detections (any order, 0..n) -> {"left": frame | None, "right": ...}."""
        frames = self._dedupe(list(detections))
        best: tuple[float, tuple[str, ...]] | None = None
        for slots in permutations(SLOTS, len(frames)):
            cost = sum(self._cost(f, s) for f, s in zip(frames, slots, strict=True))
            if best is None or cost < best[0] - 1e-12:
                best = (cost, slots)
        out: dict[str, HandFrame | None] = dict.fromkeys(SLOTS)
        for f, slot in zip(frames, best[1] if best else (), strict=True):
            if f.handedness != slot:
                self.relabelled += 1
                f = dataclasses.replace(f, handedness=slot)
            out[slot] = f
        self._advance(out)
        return out

    def _advance(self, out: dict[str, HandFrame | None]) -> None:
        a = self.config.velocity_smoothing
        for slot, f in out.items():
            track = self._tracks[slot]
            if f is None:
                if track is not None:
                    track.missed += 1
                    if track.missed > self.config.max_missed:
                        self._tracks[slot] = None
                continue
            wrist = f.landmarks_2d[WRIST].copy()
            if track is None:
                self._tracks[slot] = _Track(wrist, np.zeros(2), hand_size(f))
                continue
            step = (wrist - track.position) / (track.missed + 1)
            track.velocity = a * step + (1.0 - a) * track.velocity
            track.position = wrist
            track.size = hand_size(f)
            track.missed = 0
