"""Retargeting configs: one YAML per robot hand (`configs/<robot>.yaml`), validated on load.

A config says which human key vectors (MediaPipe landmark a -> b) match which robot vectors
(site A -> B, or the site itself from the hand base), with what weight and scale, plus the
solver settings. `RetargetConfig.build(hand_model, ctrl_from_q)` returns the retargeter for a
robot's hand model (dex-retargeting's convention: a config describes one robot, `build()` makes
its retargeter). Every problem found on load is one line naming the file, the key and what is
accepted.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
import yaml
from numpy.typing import NDArray

if TYPE_CHECKING:
    import mujoco

    from oat_teleop.retarget.solver import HandRetargeter

MatchKind = Literal["vector", "distance"]
BASE = "base"  # the robot hand base (world origin) as the start of a robot vector

#: robot frame (+x out of the palm, +z to the fingertips) from the human palm frame
#: (+x to the middle MCP, +z out of the palm): robot x = human z, robot z = human x, y = -y.
DEFAULT_ROBOT_R_HUMAN = ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0))

_MATCH_KEYS = ("human", "robot", "kind", "weight", "offset", "optional", "alpha")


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
        if self.alpha is not None and not self.alpha > 0:
            raise ValueError(f"alpha must be positive, got {self.alpha}")
        object.__setattr__(self, "human", (int(self.human[0]), int(self.human[1])))
        object.__setattr__(self, "robot", (str(self.robot[0]), str(self.robot[1])))

    @classmethod
    def from_dict(cls, d: dict) -> VectorMatch:
        if not isinstance(d, dict):
            raise ValueError(f"a vector entry must be a mapping, got {d!r}")
        unknown = set(d) - set(_MATCH_KEYS)
        if unknown:
            raise ValueError(f"unknown vector keys {sorted(unknown)}; valid: {list(_MATCH_KEYS)}")
        for key in ("human", "robot"):
            if not isinstance(d.get(key), list | tuple):
                raise ValueError(f"vector entry {d} needs '{key}': a pair")
        return cls(
            human=tuple(d["human"]),
            robot=tuple(d["robot"]),
            kind=d.get("kind", "vector"),
            weight=float(d.get("weight", 1.0)),
            offset=float(d.get("offset", 0.0)),
            optional=bool(d.get("optional", False)),
            alpha=None if d.get("alpha") is None else float(d["alpha"]),
        )

    def to_dict(self) -> dict:
        out = {"human": list(self.human), "robot": list(self.robot), "kind": self.kind}
        out.update(weight=self.weight, offset=self.offset, optional=self.optional)
        if self.alpha is not None:
            out["alpha"] = self.alpha
        return out


@dataclass(frozen=True)
class RetargetConfig:
    """The retargeting of one robot hand (one YAML file, `configs/<robot>.yaml`).

    name: the robot it is for (its `oat_envs.ROBOTS` name); alpha: human->robot size scale;
    beta [m^2/rad^2 or m^2/m^2]: smoothness weight; robot_R_human (3, 3): robot hand frame from
    the human palm frame (of a right hand; left hands are mirrored to right ones first). The
    solve stops when no joint moves more than `tolerance` or the cost falls by less than
    `cost_tolerance` (relative) in an iteration. `grasp` says in words which grasp the config
    retargets (documentation, shown in the robots README). `restarts`: extra starts of each
    solve on the first frame after a reset and then every `restart_every` frames, each a
    mapping joint name -> value [rad or m] applied to the warm start (for joints whose cost has
    a second minimum the warm start can sink into, e.g. a thumb with a wide range; the solver
    says when a restart's solution replaces the warm start's).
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
    grasp: str = ""
    restarts: tuple[tuple[tuple[str, float], ...], ...] = ()
    restart_every: int = 10

    def __post_init__(self) -> None:
        if not self.vectors:
            raise ValueError(f"config {self.name!r} has no vectors to match")
        if not (self.alpha > 0 and self.beta >= 0 and self.max_iterations >= 1):
            raise ValueError(
                f"need alpha > 0, beta >= 0, max_iterations >= 1; got {self.alpha}, {self.beta}, "
                f"{self.max_iterations}"
            )
        if self.restart_every < 1:
            raise ValueError(f"restart_every must be >= 1 frame, got {self.restart_every}")
        if not (self.tolerance > 0 and self.cost_tolerance >= 0 and self.damping > 0):
            raise ValueError(
                f"need tolerance > 0, cost_tolerance >= 0, damping > 0; got {self.tolerance}, "
                f"{self.cost_tolerance}, {self.damping}"
            )
        r = np.asarray(self.robot_R_human, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
            raise ValueError(f"robot_R_human must be a 3x3 rotation, got {r.tolist()}")
        if np.linalg.det(r) < 0:
            raise ValueError("robot_R_human must have det +1 (a rotation, not a reflection)")
        object.__setattr__(self, "robot_R_human", tuple(tuple(row) for row in r.tolist()))
        object.__setattr__(self, "vectors", tuple(self.vectors))
        object.__setattr__(self, "restarts", _parse_restarts(self.restarts))

    @classmethod
    def from_dict(cls, d: dict) -> RetargetConfig:
        if not isinstance(d, dict):
            raise ValueError(f"a retarget config must be a mapping, got {type(d).__name__}")
        d = dict(d)
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(
                f"unknown retarget config keys {sorted(unknown)}; valid: {sorted(known)}"
            )
        missing = {"name", "vectors"} - set(d)
        if missing:
            raise ValueError(f"retarget config lacks the required keys {sorted(missing)}")
        if not isinstance(d["vectors"], list):
            raise ValueError("'vectors' must be a list of {human: [a, b], robot: [A, B]} entries")
        vectors = tuple(VectorMatch.from_dict(v) for v in d.pop("vectors"))
        try:
            for key in ("alpha", "beta", "tolerance", "cost_tolerance", "damping"):
                if key in d:
                    d[key] = float(d[key])
            for key in ("max_iterations", "restart_every"):
                if key in d:
                    d[key] = int(d[key])
        except (TypeError, ValueError) as e:
            raise ValueError(f"retarget config: a numeric key has a non-number value ({e})") from e
        return cls(vectors=vectors, **d)

    @classmethod
    def from_yaml(cls, path: str | Path) -> RetargetConfig:
        """Load and validate a config file; any problem is a ValueError naming the file."""
        p = Path(path)
        if not p.is_file():
            raise ValueError(f"retarget config {p} does not exist")
        return cls._parse(p.read_text(), str(p))

    @classmethod
    def _parse(cls, text: str, where: str) -> RetargetConfig:
        try:
            return cls.from_dict(yaml.safe_load(text))
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            problem = getattr(e, "problem", None) or type(e).__name__
            raise ValueError(f"{where}: not valid YAML{at} ({problem})") from e
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from e

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "grasp": self.grasp,
            "alpha": self.alpha,
            "beta": self.beta,
            "robot_R_human": [list(r) for r in self.robot_R_human],
            "max_iterations": self.max_iterations,
            "tolerance": self.tolerance,
            "cost_tolerance": self.cost_tolerance,
            "damping": self.damping,
            "vectors": [v.to_dict() for v in self.vectors],
            "restarts": [dict(r) for r in self.restarts],
            "restart_every": self.restart_every,
        }

    def build(
        self,
        hand_model: mujoco.MjModel,
        ctrl_from_q: Callable[[NDArray], NDArray] | None = None,
    ) -> HandRetargeter:
        """The retargeter of this config for the robot's hand-only model (and its q -> ctrl
        map, e.g. `ROBOTS[name].hand_model()`, `.hand_ctrl_from_q`)."""
        from oat_teleop.retarget.solver import HandRetargeter

        return HandRetargeter(hand_model, self, ctrl_from_q)


def _parse_restarts(restarts) -> tuple[tuple[tuple[str, float], ...], ...]:
    """`restarts` as a tuple of ((joint, value), ...) from a list of mappings (or that tuple)."""
    if isinstance(restarts, dict) or not isinstance(restarts, list | tuple):
        raise ValueError("'restarts' must be a list of {joint_name: value} mappings")
    out = []
    for r in restarts:
        items = r.items() if isinstance(r, dict) else r
        try:
            pairs = tuple(sorted((str(k), float(v)) for k, v in items))
        except (TypeError, ValueError) as e:
            raise ValueError(f"a restart must map joint names to numbers, got {r!r}") from e
        if not pairs or not all(np.isfinite(v) for _, v in pairs):
            raise ValueError(f"a restart must set at least one joint to a finite value: {r!r}")
        out.append(pairs)
    return tuple(out)


def shipped_configs() -> tuple[str, ...]:
    """Names of the configs shipped in `oat_teleop/retarget/configs/` (one per robot)."""
    folder = importlib.resources.files("oat_teleop.retarget") / "configs"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def load_config(name: str | Path) -> RetargetConfig:
    """A shipped config by robot name (see `shipped_configs()`), or a YAML file by path."""
    if isinstance(name, Path) or str(name).endswith((".yaml", ".yml")):
        return RetargetConfig.from_yaml(name)
    shipped = shipped_configs()
    if name not in shipped:
        raise ValueError(
            f"no retarget config for robot {name!r}; shipped: {list(shipped)} "
            "(or pass a path to a YAML file)"
        )
    res = importlib.resources.files("oat_teleop.retarget") / "configs" / f"{name}.yaml"
    cfg = RetargetConfig._parse(res.read_text(), f"configs/{name}.yaml")
    if cfg.name != name:
        raise ValueError(f"configs/{name}.yaml: its name is {cfg.name!r}, expected {name!r}")
    return cfg
