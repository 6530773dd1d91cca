"""The action space, owned by the env (Gymnasium's convention): names, slices, packing.

One arm's block is `[ee position (3, m, robot base frame), ee rotation (6, the first two
columns of the rotation matrix), hand targets (n, the hand actuators)]`; its robot declares it
(`RobotSpec.action_layout`, an `ArmActionLayout`). The env's `ActionLayout` lays out one block
per arm, named `arm0`, `arm1`, ...: the named blocks are `"<arm>/ee_pos"`, `"<arm>/ee_rot6d"`
and `"<arm>/hand"`. With one arm the element names are the arm's own (`wrist_x` ...), so
single-arm datasets keep their feature names; with several they are prefixed (`arm0.wrist_x`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

ARM_BLOCKS: tuple[str, ...] = ("ee_pos", "ee_rot6d", "hand")
"""The named blocks of one arm, in action order."""


def rot6_from_matrix(rotation: NDArray) -> NDArray:
    """(3, 3) rotation -> (6,) its first two columns, column-major [r00 r10 r20 r01 r11 r21]."""
    r = np.asarray(rotation, dtype=np.float64)
    return np.concatenate([r[:, 0], r[:, 1]])


def matrix_from_rot6(rot6: NDArray, min_norm: float = 1e-3, max_cos: float = 0.99) -> NDArray:
    """(6,) first two columns -> (3, 3) rotation by Gram-Schmidt.

    Raises ValueError for a degenerate input (a near-zero column or near-parallel columns),
    which must be rejected rather than silently turned into an arbitrary rotation.
    """
    v = np.asarray(rot6, dtype=np.float64).reshape(6)
    # On Python floats: numpy's per-call overhead on 3-vectors (norm, cross, stack) was ~0.1 ms
    # of a ~1.2 ms env step (benchmarks/README.md, env step).
    a0, a1, a2, b0, b1, b2 = v.tolist()
    na = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    nb = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    if not (math.isfinite(na) and math.isfinite(nb)) or na < min_norm or nb < min_norm:
        raise ValueError(
            f"degenerate 6D rotation {v.tolist()}: both columns need norm >= {min_norm}"
        )
    x0, x1, x2 = a0 / na, a1 / na, a2 / na
    xb = x0 * b0 + x1 * b1 + x2 * b2
    if abs(xb / nb) > max_cos:
        raise ValueError(f"degenerate 6D rotation {v.tolist()}: the two columns are near-parallel")
    y0, y1, y2 = b0 - xb * x0, b1 - xb * x1, b2 - xb * x2
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
    return np.array(
        [
            [x0, y0, x1 * y2 - x2 * y1],
            [x1, y1, x2 * y0 - x0 * y2],
            [x2, y2, x0 * y1 - x1 * y0],
        ]
    )


@dataclass(frozen=True)
class ArmActionLayout:
    """One arm's block of the action: ee position (3), ee rotation (6D), hand targets (n).

    Slices are relative to the block's start. Attributes:
        hand_names: the hand actuators, in action order.
        hand_low, hand_high: their ctrl ranges (the action space's bounds for the hand).
    """

    hand_names: tuple[str, ...]
    hand_low: tuple[float, ...] = field(default=())
    hand_high: tuple[float, ...] = field(default=())

    POSITION = slice(0, 3)
    ROTATION = slice(3, 9)

    def __post_init__(self) -> None:
        n = len(self.hand_names)
        if len(self.hand_low) != n or len(self.hand_high) != n:
            raise ValueError(f"hand_low/hand_high must each have {n} entries (one per hand name)")

    @property
    def hand(self) -> slice:
        return slice(9, 9 + len(self.hand_names))

    @property
    def size(self) -> int:
        return 9 + len(self.hand_names)

    @property
    def names(self) -> list[str]:
        return (
            ["wrist_x", "wrist_y", "wrist_z"]
            + [f"wrist_r{row}{col}" for col in range(2) for row in range(3)]
            + list(self.hand_names)
        )

    def block_slices(self) -> dict[str, slice]:
        """{block name: slice} for `ARM_BLOCKS`, relative to the block's start."""
        return {"ee_pos": self.POSITION, "ee_rot6d": self.ROTATION, "hand": self.hand}

    def pack(self, position: NDArray, rotation: NDArray, hand: NDArray) -> NDArray:
        hand = np.asarray(hand, dtype=np.float64).reshape(-1)
        if hand.shape[0] != len(self.hand_names):
            raise ValueError(
                f"hand targets have {hand.shape[0]} entries, the layout names "
                f"{len(self.hand_names)}: {list(self.hand_names)}"
            )
        return np.concatenate(
            [np.asarray(position, float).reshape(3), rot6_from_matrix(rotation), hand]
        )

    def unpack(self, action: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        """action -> (position (3,), rotation (3, 3), hand (n,)); ValueError on bad input."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.size,):
            raise ValueError(
                f"action must have shape ({self.size},) for layout {self.names}, got {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            bad = [n for n, v in zip(self.names, a, strict=True) if not np.isfinite(v)]
            raise ValueError(f"action has non-finite entries {bad} (layout {self.names})")
        return a[self.POSITION].copy(), matrix_from_rot6(a[self.ROTATION]), a[self.hand].copy()


ArmCommand = tuple[NDArray, NDArray, NDArray]
"""(ee position (3,) [m], ee rotation (3, 3), hand targets (n,)) of one arm."""


@dataclass(frozen=True)
class ActionLayout:
    """The env's whole action: one `ArmActionLayout` block per arm, concatenated in order.

    Attributes:
        arms: the blocks, in action order.
        arm_names: their names (default `arm0`, `arm1`, ...), the prefixes of the block names.

    With one arm, `pack` / `unpack` / `hand_names` / `hand_low` / `hand_high` are that arm's
    (the single-arm calls the expert, the interfaces and the recorder make); with several,
    use `pack_arms` / `unpack_arms`.
    """

    arms: tuple[ArmActionLayout, ...]
    arm_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        arms = tuple(self.arms)
        if not arms:
            raise ValueError("an ActionLayout needs at least one arm")
        names = tuple(self.arm_names) or tuple(f"arm{i}" for i in range(len(arms)))
        if len(names) != len(arms) or len(set(names)) != len(names):
            raise ValueError(f"arm_names must be {len(arms)} distinct names, got {names}")
        object.__setattr__(self, "arms", arms)
        object.__setattr__(self, "arm_names", names)

    # ------------------------------------------------------------------ structure

    @property
    def size(self) -> int:
        return sum(a.size for a in self.arms)

    def arm_slices(self) -> dict[str, slice]:
        """{arm name: its block's slice of the action}."""
        out, start = {}, 0
        for name, arm in zip(self.arm_names, self.arms, strict=True):
            out[name] = slice(start, start + arm.size)
            start += arm.size
        return out

    @property
    def blocks(self) -> dict[str, slice]:
        """{"<arm>/ee_pos" | "<arm>/ee_rot6d" | "<arm>/hand": slice of the action}."""
        out = {}
        for (name, whole), arm in zip(self.arm_slices().items(), self.arms, strict=True):
            for block, s in arm.block_slices().items():
                out[f"{name}/{block}"] = slice(whole.start + s.start, whole.start + s.stop)
        return out

    @property
    def names(self) -> list[str]:
        """One name per action entry (the dataset's `action` names)."""
        if len(self.arms) == 1:
            return self.arms[0].names
        return [f"{n}.{e}" for n, a in zip(self.arm_names, self.arms, strict=True) for e in a.names]

    def bounds(
        self, position_low: Sequence[float], position_high: Sequence[float]
    ) -> tuple[NDArray, NDArray]:
        """(low, high) of the action space: the given ee position box, [-1, 1] for the 6D
        rotation entries, each hand's ctrl range."""
        low = [np.r_[position_low, [-1.0] * 6, a.hand_low] for a in self.arms]
        high = [np.r_[position_high, [1.0] * 6, a.hand_high] for a in self.arms]
        return np.concatenate(low), np.concatenate(high)

    # ------------------------------------------------------------------ packing

    def pack_arms(self, commands: Sequence[ArmCommand]) -> NDArray:
        """One (position, rotation, hand) per arm -> the action (size,)."""
        if len(commands) != len(self.arms):
            raise ValueError(
                f"need one command per arm {list(self.arm_names)}, got {len(commands)}"
            )
        return np.concatenate([a.pack(*c) for a, c in zip(self.arms, commands, strict=True)])

    def unpack_arms(self, action: NDArray) -> list[ArmCommand]:
        """The action (size,) -> one (position, rotation, hand) per arm; ValueError naming the
        layout on a wrong shape, a non-finite entry or a degenerate rotation."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.size,):
            raise ValueError(
                f"action must have shape ({self.size},) for layout {self.names}, got {a.shape}"
            )
        return [
            arm.unpack(a[s]) for arm, s in zip(self.arms, self.arm_slices().values(), strict=True)
        ]

    def _single(self) -> ArmActionLayout:
        if len(self.arms) != 1:
            raise ValueError(
                f"this layout has {len(self.arms)} arms {list(self.arm_names)}: "
                "use pack_arms / unpack_arms"
            )
        return self.arms[0]

    def pack(self, position: NDArray, rotation: NDArray, hand: NDArray) -> NDArray:
        """Single-arm layouts: (position (3,), rotation (3, 3), hand (n,)) -> action."""
        return self._single().pack(position, rotation, hand)

    def unpack(self, action: NDArray) -> ArmCommand:
        """Single-arm layouts: action -> (position (3,), rotation (3, 3), hand (n,))."""
        return self._single().unpack(action)

    @property
    def hand_names(self) -> tuple[str, ...]:
        return self._single().hand_names

    @property
    def hand_low(self) -> tuple[float, ...]:
        return self._single().hand_low

    @property
    def hand_high(self) -> tuple[float, ...]:
        return self._single().hand_high
