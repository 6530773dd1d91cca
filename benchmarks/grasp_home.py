"""Grasp-oriented homes for the dexterous hands (issue 12): the arm's IK solutions of a home
with the hand already in its grasp orientation, and whether the IK brings the arm back to each
after tests/oat_envs/test_robustness.py's worst action sequences.

The home pose: the expert's grasp orientation (`grasp.grasp_rotvec`) at the UR5e home's grasp
yaw + `--dyaw`, the grasp centre where the robot's current home puts it (+ `--dz`). For each
distinct solution (damped least squares from random starts, or from `--start`), the IK alone
(`OatEnv.ik`, built with that home: its joint windows are home +- pi) runs each worst sequence,
then the home command for 5 s; printed: the time the command comes within 1 mm / 0.5 deg of
home (None: never, a local minimum) and the lowest IK geom [mm]. The command does not depend
on the simulation (the IK starts from its previous command), so this is exact for the command;
tests/oat_envs/test_robustness.py then checks the simulated arm.

    uv run python -m benchmarks.grasp_home --robot ur5e_shadow --dyaw 0.3
    uv run python -m benchmarks.grasp_home --robot ur5e_allegro --posture-cost 0.1 \
        --start=-1.9457,-0.896,0.73,0.2681,-0.4816,-0.055
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import gymnasium as gym
import mink
import mujoco
import numpy as np

import oat_envs
from oat_envs.ik import IKConfig
from oat_envs.robots import ROBOTS
from oat_envs.tasks.expert import topdown_rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "oat_envs"))
import test_robustness as robustness  # noqa: E402  (the test's sequences and lowest_point)


def home_target(robot: str, dz: float, dyaw: float) -> tuple[np.ndarray, np.ndarray]:
    """(ee position (3,), ee rotation (3, 3)) of the grasp-oriented home."""
    env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    u = env.unwrapped
    g = u.robot.grasp
    r_ge = mink.SO3.exp(np.asarray(g.grasp_rotvec)).as_matrix()
    p0, r0 = u.ik.fk(np.asarray(u.robot.home_arm_q))
    tcp = p0 + r0 @ np.asarray(g.tcp_offset) + np.array([0.0, 0.0, dz])
    gh = r0 @ r_ge.T
    rot = topdown_rotation(float(np.arctan2(gh[1, 1], gh[0, 1])) + dyaw) @ r_ge
    env.close()
    return tcp - rot @ np.asarray(g.tcp_offset), rot


def solutions(robot: str, p, rot, starts: list[np.ndarray]) -> list[np.ndarray]:
    """Distinct arm q reaching (p, rot) exactly (from several starts wrapped to [-pi, pi))."""
    env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    u = env.unwrapped
    m = u.ik.model
    d = mujoco.MjData(m)
    site = m.site(u.robot.ee_site).id
    adr = u.ik.arm_qpos_adr
    jac = np.zeros((6, m.nv))
    out: list[np.ndarray] = []
    for q in starts:
        q = np.asarray(q, float).copy()
        for _ in range(300):
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            rc = d.site_xmat[site].reshape(3, 3)
            e = np.concatenate([p - d.site_xpos[site], mink.SO3.from_matrix(rot @ rc.T).log()])
            if np.linalg.norm(e) < 1e-9:
                break
            mujoco.mj_jacSite(m, d, jac[:3], jac[3:], site)
            j = jac[:, adr]
            q = q + np.clip(j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(6), e), -0.1, 0.1)
        if np.linalg.norm(e) > 1e-6:
            continue
        if len(starts) > 1:  # random starts: one representative per solution
            q = (q + np.pi) % (2 * np.pi) - np.pi
        if not any(np.allclose(q, s, atol=1e-3) for s in out):
            out.append(q)
    env.close()
    return out


def recovery(robot: str, q: np.ndarray, posture_cost: float) -> dict[str, tuple]:
    """Per worst sequence: (time [s] the IK command is back within 1 mm / 0.5 deg of home or
    None, lowest IK geom [m])."""
    spec = ROBOTS[robot]
    ROBOTS._cache[robot] = dataclasses.replace(spec, home_arm_q=tuple(float(x) for x in q))
    try:
        env = gym.make(
            oat_envs.ENV_IDS["Stack"], robot=robot, ik_config=IKConfig(posture_cost=posture_cost)
        )
    finally:
        ROBOTS._cache[robot] = spec
    u = env.unwrapped
    ik = u.ik
    home_pos, home_rot = ik.fk(q)
    hand = np.asarray(u.robot.grasp.open_ctrl)
    out = {}
    for name, seq in robustness.worst_sequences(u, home_pos, home_rot, hand).items():
        ik.reset(q)
        low, back = np.inf, None
        targets = [u.layout.unpack(np.clip(a, u._action_low, u._action_high))[:2] for a in seq]
        for k in range(len(seq) + 150):
            pos, rot = targets[k] if k < len(seq) else (home_pos, home_rot)
            res = ik.solve(pos, rot, u.control_dt)
            dd = ik.configuration.data
            geoms = ik.table_limit.geoms
            low = min(low, min(robustness.lowest_point(ik.model, dd, g) for g in geoms))
            reached = res.position_error < 1e-3 and res.rotation_error < np.deg2rad(0.5)
            if k >= len(seq) and back is None and reached:
                back = (k + 1 - len(seq)) * u.control_dt
        out[name] = (back, low)
    env.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", required=True, choices=list(oat_envs.ROBOTS))
    ap.add_argument("--dz", type=float, default=0.0, help="grasp centre raised by this [m]")
    ap.add_argument("--dyaw", type=float, default=0.0, help="hand turned about z by this [rad]")
    ap.add_argument("--start", help="one start arm q, comma-separated (default: 40 random)")
    ap.add_argument("--posture-cost", type=float, default=IKConfig().posture_cost)
    a = ap.parse_args()
    p, rot = home_target(a.robot, a.dz, a.dyaw)
    if a.start:
        starts = [np.array([float(x) for x in a.start.split(",")])]
    else:
        starts = list(np.random.default_rng(0).uniform(-np.pi, np.pi, (40, 6)))
    print(f"{a.robot}: dz {a.dz} m, dyaw {a.dyaw} rad, IK posture cost {a.posture_cost}")
    for q in solutions(a.robot, p, rot, starts):
        res = recovery(a.robot, q, a.posture_cost)
        bad = [n for n, (t, low) in res.items() if t is None or low < -0.001]
        worst = max((t if t is not None else np.inf) for t, _ in res.values())
        print(f"q {np.round(q, 4).tolist()}: slowest return {worst:.2f} s; not home: {bad}")


if __name__ == "__main__":
    main()
