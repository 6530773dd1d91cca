"""Fit the synthetic person's human pinch (`oat_teleop.hand_model.PinchShape`) to a robot hand.

The person shapes their pinch so that the robot hand, *as retargeted* (the robot's config in
`oat_teleop/retarget/configs/`), closes on the object where the task plan puts it. The cost, on
the retargeted robot fingertips (thumb, index, middle; ring for clearance) at closure 0 and 1:
- open: the thumb -> index/middle line along the scripted expert's pre-grasp one, its aperture
  the expert's, each tip clear of a 4.5 cm cube centred at `grasp.tcp_offset` along that line
  and within 12 mm of it, the pinch centre at `tcp_offset`;
- closed: the tips within 2 cm of each other, the centre at `tcp_offset`, the thumb and the
  fingers moving towards each other along the line (opposition); the ring finger 6.5 cm away.
Nelder-Mead from a start, with random restarts; prints the shape for
`collect.operators.PINCH_SHAPES`. The expert's pose is only the geometric reference of where
a good pinch lies; the synthetic operator's robot hand still closes by retargeting the human
hand.

    uv run python -m benchmarks.fit_human_pinch --robot ur5e_allegro --restarts 3
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
from scipy.optimize import minimize

from oat_envs import ROBOTS
from oat_teleop.hand_model import HandModel, PinchShape, pinch_pose
from oat_teleop.retarget import load_config

DEFAULT = PinchShape()
LOW = np.zeros(14)
HIGH = np.r_[np.full(12, 1.6), 1.0, 1.0]


def shape_of(x: np.ndarray) -> PinchShape:
    x = np.clip(np.asarray(x, float), LOW, HIGH)
    t = [tuple(round(float(v), 3) for v in x[i : i + 3]) for i in (0, 3, 6, 9)]
    return PinchShape(
        *t, opposition_open=round(float(x[12]), 3), opposition_close=round(float(x[13]), 3)
    )


def vector_of(s: PinchShape) -> np.ndarray:
    return np.r_[
        s.finger_open,
        s.finger_close,
        s.thumb_open,
        s.thumb_close,
        s.opposition_open,
        s.opposition_close,
    ]


class PinchFit:
    def __init__(self, robot: str) -> None:
        spec = ROBOTS[robot]
        self.spec, self.model = spec, spec.hand_model()
        self.data = mujoco.MjData(self.model)
        self.rt = load_config(robot).build(self.model, spec.hand_ctrl_from_q)
        self.hand = HandModel("right")
        g = spec.grasp
        self.tcp = np.asarray(g.tcp_offset, float)
        th, ix, md, _ = self.fk(g.open_ctrl)
        a = (ix + md) / 2 - th
        self.aperture = float(np.linalg.norm(a))
        self.axis = a / self.aperture

    def fk(self, ctrl) -> list[np.ndarray]:
        self.data.qpos[:] = self.spec.hand_q_from_ctrl(np.asarray(ctrl, float))
        mujoco.mj_kinematics(self.model, self.data)
        names = ("thumb_tip", "index_tip", "middle_tip", "ring_tip")
        return [self.data.site(s).xpos.copy() for s in names]

    def robot_tips(self, shape: PinchShape, c: float) -> list[np.ndarray]:
        self.rt.reset()
        kp = self.hand.keypoints(pinch_pose(c, shape=shape), np.eye(3), np.zeros(3))
        for _ in range(6):  # converge the warm-started solve
            ctrl = self.rt.retarget(kp - kp[0], np.eye(3))
        return self.fk(ctrl)

    def cost(self, x: np.ndarray, verbose: bool = False) -> float:
        x = np.asarray(x, float)
        xc = np.clip(x, LOW, HIGH)
        pen = 100.0 * float(((x - xc) ** 2).sum())
        s = PinchShape(
            tuple(xc[0:3]), tuple(xc[3:6]), tuple(xc[6:9]), tuple(xc[9:12]), xc[12], xc[13]
        )
        th0, ix0, md0, rg0 = self.robot_tips(s, 0.0)
        th1, ix1, md1, rg1 = self.robot_tips(s, 1.0)
        ax, tcp = self.axis, self.tcp
        f0, f1 = (ix0 + md0) / 2, (ix1 + md1) / 2
        a0 = f0 - th0
        n0 = float(np.linalg.norm(a0))
        terms = {
            "open_axis": 5.0 * (1.0 - (a0 @ ax) / n0),
            "aperture": (n0 - self.aperture) ** 2 / 0.02**2,
            "centre_open": float(np.sum(((f0 + th0) / 2 - tcp) ** 2)) / 0.01**2,
            "centre_closed": 2.0 * float(np.sum(((f1 + th1) / 2 - tcp) ** 2)) / 0.01**2,
            "closed": max(0.0, float(np.linalg.norm(f1 - th1)) - 0.02) ** 2 / 0.01**2,
            "index_middle": max(0.0, float(np.linalg.norm(ix1 - md1)) - 0.03) ** 2 / 0.01**2,
        }
        dth, df = th1 - th0, f1 - f0
        terms["opposition"] = 3.0 * (
            (1 - dth @ ax / max(np.linalg.norm(dth), 1e-6))
            + (1 + df @ ax / max(np.linalg.norm(df), 1e-6))
        )
        clear = 0.0
        for p, sign in ((th0, -1.0), (ix0, 1.0), (md0, 1.0)):
            r = p - tcp
            along = sign * float(r @ ax)
            perp = float(np.linalg.norm(r - (r @ ax) * ax))
            clear += 4 * max(0.0, 0.05 - along) ** 2 / 0.005**2
            clear += max(0.0, perp - 0.012) ** 2 / 0.005**2
        terms["clear"] = clear
        terms["ring"] = sum(
            max(0.0, 0.065 - float(np.linalg.norm(r - tcp))) ** 2 / 0.005**2 for r in (rg0, rg1)
        )
        total = pen + sum(terms.values())
        if verbose:
            print({k: round(float(v), 3) for k, v in terms.items()}, "total", round(total, 3))
            print("open aperture", round(n0, 4), "expert", round(self.aperture, 4))
        return total


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", required=True, help="a dexterous robot of oat_envs.ROBOTS")
    p.add_argument("--restarts", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    if a.robot not in ROBOTS:
        raise SystemExit(f"unknown robot {a.robot!r}; valid: {sorted(ROBOTS)}")
    from collect.session import human_pinch

    fit = PinchFit(a.robot)
    x0 = vector_of(human_pinch(a.robot))
    best = (fit.cost(x0), x0)
    print("start", round(best[0], 3))
    rng = np.random.default_rng(a.seed)
    for k in range(a.restarts):
        start = best[1] if k == 0 else np.clip(best[1] + rng.normal(0, 0.25, 14), LOW, HIGH)
        r = minimize(fit.cost, start, method="Nelder-Mead", options={"maxfev": 900})
        if r.fun < best[0]:
            best = (float(r.fun), r.x)
        print(f"restart {k}: {r.fun:.3f}", flush=True)
    fit.cost(best[1], verbose=True)
    print(repr(shape_of(best[1])))


if __name__ == "__main__":
    main()
