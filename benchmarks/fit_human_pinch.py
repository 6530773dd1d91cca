"""Fit the synthetic person's human pinch (`oat_teleop.hand_model.PinchShape`) to a robot hand.

The person shapes their pinch so that the robot hand, *as retargeted* (the robot's config in
`oat_teleop/retarget/configs/`), closes on the object where the task plan puts it. The cost, on
the retargeted robot fingertips (thumb, index, middle; ring for clearance) at closure 0 and 1:
- open: the thumb -> index/middle line along the scripted expert's pre-grasp one, its aperture
  the expert's, each tip clear of a 4.5 cm cube centred at `grasp.tcp_offset` along that line
  and within 12 mm of it, the pinch centre at `tcp_offset`; every collision geom of the open
  hand (phalanges and palm, not only the tips) at least `CLEARANCE` from the cube (at
  `tcp_offset`, turned as the expert holds the hand over it: `grasp.grasp_rotvec`) and above
  the table it stands on (MuJoCo's `mj_geomDistance` on the robot's own collision geoms);
- closed: the thumb tip 2 cm from the index/middle tips (or as far as the expert's pinch stops
  short of that: the Allegro's 6 cm, its squeeze ~1 cm into the cube), the centre at
  `tcp_offset`, the thumb and the fingers moving towards each other along the line
  (opposition); the ring finger 6.5 cm away.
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
CUBE_HALF = 0.0225  # m, the tasks' cube (PickPlace, Stack)
#: [m] how far every geom of the open robot hand keeps from the cube: the hand arrives up to
#: ~2.4 cm off the cube centre on the focal guess (benchmarks/README.md, Shadow seed 1), and a
#: phalanx touching the cube before the close pushes it away
CLEARANCE = 0.015
TABLE_CLEARANCE = 0.005  # m, every geom of the open and the closed hand above the table
CLOSED = 0.02  # m, thumb tip -> index/middle tips' midpoint of a fully closed pinch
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
        th, ix, md, _ = self.fk(g.close_ctrl)
        # the closed pinch's thumb -> fingers distance: the expert's where its pinch stops short
        # of closing (the Allegro: 6 cm, a squeeze of ~1 cm into the cube), else CLOSED; the
        # close is then bounded by the object as the expert's is, not driven through it
        self.closed = max(CLOSED, float(np.linalg.norm((ix + md) / 2 - th)))
        self._obstacles(spec)

    def _obstacles(self, spec) -> None:
        """The cube and the table in the ee frame, in a copy of the hand model, for the
        clearance of every robot collision geom (`mj_geomDistance`)."""
        r_grasp_ee = np.zeros(9)
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, *_axis_angle(self.spec.grasp.grasp_rotvec))
        mujoco.mju_quat2Mat(r_grasp_ee, quat)
        r_ee_grasp = r_grasp_ee.reshape(3, 3).T  # grasp-frame axes in the ee frame
        hs = spec.build_hand_spec()
        q_cube = np.zeros(4)
        mujoco.mju_mat2Quat(q_cube, r_ee_grasp.ravel())
        world = hs.worldbody
        world.add_geom(
            name="fit_cube", type=mujoco.mjtGeom.mjGEOM_BOX, size=[CUBE_HALF] * 3,
            pos=self.tcp.tolist(), quat=q_cube.tolist(), contype=0, conaffinity=0,
        )  # fmt: skip
        # the table: the plane under the cube; grasp z points down, the plane's normal up
        up = -r_ee_grasp[:, 2]
        q_table = np.zeros(4)
        mujoco.mju_quatZ2Vec(q_table, up)
        world.add_geom(
            name="fit_table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01],
            pos=(self.tcp - CUBE_HALF * up).tolist(), quat=q_table.tolist(),
            contype=0, conaffinity=0,
        )  # fmt: skip
        self.cmodel = hs.compile()
        self.cdata = mujoco.MjData(self.cmodel)
        m = self.cmodel
        self.cube_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "fit_cube")
        self.table_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "fit_table")
        self.hand_geoms = [
            g
            for g in range(m.ngeom)
            if g not in (self.cube_id, self.table_id)
            and (m.geom_contype[g] or m.geom_conaffinity[g])
        ]

    def clearances(self, ctrl) -> tuple[np.ndarray, np.ndarray]:
        """(distance of each hand collision geom to the cube, to the table) [m] at `ctrl`
        (negative: penetration; capped at 5 cm)."""
        m, d = self.cmodel, self.cdata
        d.qpos[:] = self.spec.hand_q_from_ctrl(np.asarray(ctrl, float))
        mujoco.mj_kinematics(m, d)
        out = [
            [mujoco.mj_geomDistance(m, d, obstacle, g, 0.05, None) for g in self.hand_geoms]
            for obstacle in (self.cube_id, self.table_id)
        ]
        return np.asarray(out[0]), np.asarray(out[1])

    def fk(self, ctrl) -> list[np.ndarray]:
        self.data.qpos[:] = self.spec.hand_q_from_ctrl(np.asarray(ctrl, float))
        mujoco.mj_kinematics(self.model, self.data)
        names = ("thumb_tip", "index_tip", "middle_tip", "ring_tip")
        return [self.data.site(s).xpos.copy() for s in names]

    def robot_ctrl(self, shape: PinchShape, c: float) -> np.ndarray:
        """The retargeted robot ctrl of the human pinch `shape` at closure `c`."""
        self.rt.reset()
        kp = self.hand.keypoints(pinch_pose(c, shape=shape), np.eye(3), np.zeros(3))
        for _ in range(6):  # converge the warm-started solve
            ctrl = self.rt.retarget(kp - kp[0], np.eye(3))
        return ctrl

    def robot_tips(self, shape: PinchShape, c: float) -> list[np.ndarray]:
        return self.fk(self.robot_ctrl(shape, c))

    def cost(self, x: np.ndarray, verbose: bool = False) -> float:
        x = np.asarray(x, float)
        xc = np.clip(x, LOW, HIGH)
        pen = 100.0 * float(((x - xc) ** 2).sum())
        s = PinchShape(
            tuple(xc[0:3]), tuple(xc[3:6]), tuple(xc[6:9]), tuple(xc[9:12]), xc[12], xc[13]
        )
        ctrl0, ctrl1 = self.robot_ctrl(s, 0.0), self.robot_ctrl(s, 1.0)
        th0, ix0, md0, rg0 = self.fk(ctrl0)
        th1, ix1, md1, rg1 = self.fk(ctrl1)
        ax, tcp = self.axis, self.tcp
        f0, f1 = (ix0 + md0) / 2, (ix1 + md1) / 2
        a0 = f0 - th0
        n0 = float(np.linalg.norm(a0))
        terms = {
            "open_axis": 5.0 * (1.0 - (a0 @ ax) / n0),
            "aperture": (n0 - self.aperture) ** 2 / 0.02**2,
            "centre_open": float(np.sum(((f0 + th0) / 2 - tcp) ** 2)) / 0.01**2,
            "centre_closed": 2.0 * float(np.sum(((f1 + th1) / 2 - tcp) ** 2)) / 0.01**2,
            "closed": (float(np.linalg.norm(f1 - th1)) - self.closed) ** 2 / 0.01**2,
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
        cube0, table0 = self.clearances(ctrl0)
        _, table1 = self.clearances(ctrl1)
        terms["clear_geoms"] = (
            float(
                (np.maximum(0.0, CLEARANCE - cube0) ** 2).sum()
                + (np.maximum(0.0, TABLE_CLEARANCE - table0) ** 2).sum()
                + (np.maximum(0.0, TABLE_CLEARANCE - table1) ** 2).sum()
            )
            / 0.005**2
        )
        terms["ring"] = sum(
            max(0.0, 0.065 - float(np.linalg.norm(r - tcp))) ** 2 / 0.005**2 for r in (rg0, rg1)
        )
        total = pen + sum(terms.values())
        if verbose:
            print({k: round(float(v), 3) for k, v in terms.items()}, "total", round(total, 3))
            m, obj = self.cmodel, mujoco.mjtObj
            names = [mujoco.mj_id2name(m, obj.mjOBJ_GEOM, g) or
                     mujoco.mj_id2name(m, obj.mjOBJ_BODY, m.geom_bodyid[g])
                     for g in self.hand_geoms]  # fmt: skip
            near = sorted(zip(cube0, names, strict=True))[:4]
            print("open: nearest to the cube", [(n, round(1000 * v, 1)) for v, n in near],
                  "mm; lowest above the table", round(1000 * float(table0.min()), 1),
                  "mm; closed:", round(1000 * float(table1.min()), 1), "mm")  # fmt: skip
            print("open aperture", round(n0, 4), "expert", round(self.aperture, 4))
        return total


def _axis_angle(rotvec) -> tuple[np.ndarray, float]:
    v = np.asarray(rotvec, float)
    angle = float(np.linalg.norm(v))
    return (v / angle if angle > 0 else np.array([0.0, 0.0, 1.0])), angle


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", required=True, help="a dexterous robot of oat_envs.ROBOTS")
    p.add_argument("--restarts", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--maxfev", type=int, default=900, help="cost evaluations per restart")
    p.add_argument(
        "--report",
        action="store_true",
        help="no fit: the cost terms and clearances of the shipped shape and the expert's poses",
    )
    a = p.parse_args()
    if a.robot not in ROBOTS:
        raise SystemExit(f"unknown robot {a.robot!r}; valid: {sorted(ROBOTS)}")
    from collect.session import human_pinch

    fit = PinchFit(a.robot)
    x0 = vector_of(human_pinch(a.robot))
    if a.report:
        print(f"{a.robot}, shipped shape:")
        fit.cost(x0, verbose=True)
        g = fit.spec.grasp
        for name, ctrl in (("open", g.open_ctrl), ("close", g.close_ctrl)):
            cube, table = fit.clearances(ctrl)
            th, ix, md, _ = fit.fk(ctrl)
            print(
                f"expert {name}: nearest geom to the cube {1000 * cube.min():.1f} mm, lowest above "
                f"the table {1000 * table.min():.1f} mm, thumb -> index/middle "
                f"{100 * np.linalg.norm((ix + md) / 2 - th):.1f} cm"
            )
        return
    best = (fit.cost(x0), x0)
    print("start", round(best[0], 3))
    rng = np.random.default_rng(a.seed)
    for k in range(a.restarts):
        start = best[1] if k == 0 else np.clip(best[1] + rng.normal(0, 0.25, 14), LOW, HIGH)
        r = minimize(fit.cost, start, method="Nelder-Mead", options={"maxfev": a.maxfev})
        if r.fun < best[0]:
            best = (float(r.fun), r.x)
        print(f"restart {k}: {r.fun:.3f}", repr(shape_of(best[1])), flush=True)
    x = bound_close(fit, best[1])
    fit.cost(x, verbose=True)
    print(repr(shape_of(x)))


def bound_close(fit: PinchFit, x: np.ndarray) -> np.ndarray:
    """The shape `x` with its close shortened, if its retargeted pinch closes past the
    expert's (`fit.closed`, thumb -> index/middle tips): the person stops closing where the
    robot pinch meets the object as the expert's does (the open pose is kept). Bisection on
    the fraction of the open -> close motion."""
    s = shape_of(x)

    def gap(c: float) -> float:
        th, ix, md, _ = fit.robot_tips(s, c)
        return float(np.linalg.norm((ix + md) / 2 - th))

    if gap(1.0) >= fit.closed - 1e-3:
        return x
    lo, hi = 0.0, 1.0
    for _ in range(12):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if gap(mid) > fit.closed else (lo, mid)
    c = (lo + hi) / 2
    y = np.array(x, float)
    for o, k in ((0, 3), (6, 9), (12, 13)):  # finger, thumb (3 each), opposition (1)
        n = 3 if o < 12 else 1
        y[k : k + n] = y[o : o + n] + c * (y[k : k + n] - y[o : o + n])
    print(f"close bounded at {c:.3f} of the fitted close: thumb -> fingers {100 * gap(c):.1f} cm")
    return y


if __name__ == "__main__":
    main()
