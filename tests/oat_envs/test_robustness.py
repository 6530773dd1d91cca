"""The env survives whatever a policy outputs: clipping, NaN, and recovery from the worst actions.

For every robot in `oat_envs.ROBOTS`: after far targets, corners of the action box, rotation
flips and random box actions, commanding the home pose reaches it within 3 s; during the whole
rollout the IK never commands an arm link or the hand base (or, for the Allegro and LEAP,
the fingers at their open pose, as the IK model holds them) below the table surface (z = 0,
also beyond the table), the simulated ones stay within LINK_TOLERANCE of it, and nothing of
the robot goes through the table.
Heights come from each geom's exact lowest point (`lowest_point`, checked against MuJoCo's
own distance query below), not from the IK.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import oat_envs
from oat_envs.scene import TABLE_CENTRE, TABLE_SIZE, subtree_geoms

ROBOT_NAMES = tuple(oat_envs.ROBOTS)
HOME_TIME_S = 3.0
HOME_TOLERANCE = (0.005, np.deg2rad(2.0))  # m, rad
IK_TOLERANCE = 0.001  # m below z = 0 allowed for the IK's commanded links (linearisation)
TABLE_TOLERANCE = 0.005  # m below the table top allowed over the table (soft contact)
# m below z = 0 allowed for the simulated links beyond the table edge, where nothing stops
# them: the position servos trail a fast command and overshoot it (worst seen: the Jaco,
# 18 mm, swinging behind the table at its 40 N m torque limit).
LINK_TOLERANCE = 0.025
G = mujoco.mjtGeom


def lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """Exact lowest world z [m] of a collision geom (mesh: its convex hull's vertices)."""
    t, s = model.geom_type[geom], model.geom_size[geom]
    up = data.geom_xmat[geom].reshape(3, 3)[2]  # world z in the geom frame
    z = data.geom_xpos[geom][2]
    if t == G.mjGEOM_SPHERE:
        return z - s[0]
    if t == G.mjGEOM_CAPSULE:
        return z - abs(up[2]) * s[1] - s[0]
    if t == G.mjGEOM_CYLINDER:
        return z - abs(up[2]) * s[1] - s[0] * np.sqrt(max(0.0, 1.0 - up[2] ** 2))
    if t == G.mjGEOM_BOX:
        return z - np.abs(up) @ s
    if t == G.mjGEOM_ELLIPSOID:
        return z - np.sqrt(np.sum((up * s) ** 2))
    if t == G.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        return z + float(np.min(model.mesh_vert[a : a + n] @ up))
    raise ValueError(f"geom type {t} not handled")


def _robot_geoms(u) -> tuple[list[int], list[int]]:
    """(rigid, fingers): collision geoms from the second arm joint on, split at the hand joints."""
    m = u.model
    arm = {m.joint(n).id for n in u.robot.arm_joint_names}
    moving = {
        m.jnt_bodyid[j] for j in range(m.njnt) if j not in arm and m.jnt_type[j] != 0
    }  # bodies of the hand joints (the free joints are the objects)

    def under_finger(b: int) -> bool:
        while b != 0 and b not in moving:
            b = m.body_parentid[b]
        return b != 0

    root = m.jnt_bodyid[m.joint(u.robot.arm_joint_names[1]).id]
    geoms = subtree_geoms(m, root)
    rigid = [g for g in geoms if not under_finger(m.geom_bodyid[g])]
    return rigid, [g for g in geoms if under_finger(m.geom_bodyid[g])]


def _over_table(xy: np.ndarray) -> bool:
    c, h = np.asarray(TABLE_CENTRE), np.asarray(TABLE_SIZE)
    return bool(np.all(np.abs(xy - c[:2]) <= h[:2]))


def _rot(axis: str) -> np.ndarray:
    return {"x": np.diag([1.0, -1.0, -1.0]), "z": np.diag([-1.0, -1.0, 1.0])}[axis]


def worst_sequences(u, home_pos, home_rot, hand) -> dict[str, list[np.ndarray]]:
    """Named action sequences, 2 s each, the worst we found for the arm."""
    lo, hi = u.action_space.low.astype(float), u.action_space.high.astype(float)
    pack = u.layout.pack
    rng = np.random.default_rng(0)
    seqs = {
        "far (-10, -10, -10) m": [pack([-10.0, -10.0, -10.0], home_rot, hand)] * 60,
        "far (10, 10, 10) m": [pack([10.0, 10.0, 10.0], home_rot, hand)] * 60,
        "under the table": [pack([0.5, 0.0, -10.0], home_rot, hand)] * 60,
        "behind, low": [pack([-0.4, 0.0, -0.1], home_rot, hand)] * 60,
        "upside down, low": [pack([0.5, 0.0, -0.1], home_rot @ _rot("x"), hand)] * 60,
        "position corners": [
            pack(np.where(bits, hi[:3], lo[:3]), home_rot, hand)
            for bits in itertools.product([False, True], repeat=3)
            for _ in range(8)
        ],
        "rotation flips": [
            pack(
                home_pos, home_rot @ (_rot("z" if k % 4 < 2 else "x") if k % 2 else np.eye(3)), hand
            )
            for k in range(60)
        ],
    }
    corners = []
    for _ in range(60):  # corners of the whole box (rotation entries +-1, a valid frame)
        a = np.where(rng.integers(0, 2, lo.shape[0]).astype(bool), hi, lo)
        if abs(a[3:6] @ a[6:9]) > 2.9:  # parallel columns: flip the second one's first entry
            a[6] = -a[6]
        corners.append(a)
    seqs["action box corners"] = corners
    return seqs


@pytest.mark.parametrize("robot", ROBOT_NAMES)
def test_recovers_home_after_worst_actions_and_never_goes_under_the_table(robot: str) -> None:
    env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    u = env.unwrapped
    rigid, fingers = _robot_geoms(u)
    assert rigid and fingers
    env.reset(seed=0)
    home_pos, home_rot = u.ee_pose()
    hand = np.asarray(u.robot.grasp.open_ctrl)
    home = u.layout.pack(home_pos, home_rot, hand)
    failures = []
    for name, seq in worst_sequences(u, home_pos, home_rot, hand).items():
        env.reset(seed=0)
        lowest_rigid = lowest_ik = np.inf
        through_table, reached_at = [], None
        for k, action in enumerate(seq + [home] * int(HOME_TIME_S * 30)):
            env.step(action)
            m, d = u.model, u.data
            lowest_rigid = min(lowest_rigid, min(lowest_point(m, d, g) for g in rigid))
            ik_m, ik_d = u.ik.model, u.ik.configuration.data
            lowest_ik = min(
                lowest_ik, min(lowest_point(ik_m, ik_d, g) for g in u.ik.table_limit.geoms)
            )
            for g in rigid + fingers:
                if _over_table(d.geom_xpos[g][:2]) and lowest_point(m, d, g) < -TABLE_TOLERANCE:
                    through_table.append(m.geom(g).name or f"geom {g}")
            if k >= len(seq) and reached_at is None:
                p, r = u.ee_pose()
                dp = np.linalg.norm(p - home_pos)
                dr = np.arccos(np.clip((np.trace(r.T @ home_rot) - 1) / 2, -1.0, 1.0))
                if dp <= HOME_TOLERANCE[0] and dr <= HOME_TOLERANCE[1]:
                    reached_at = (k + 1 - len(seq)) / 30
        assert np.all(np.isfinite(u.data.qpos)), name
        if reached_at is None:
            failures.append(f"{name}: home not reached in {HOME_TIME_S} s")
        if lowest_ik < -IK_TOLERANCE:
            failures.append(f"{name}: the IK put a link {-lowest_ik * 1000:.1f} mm below z = 0")
        if lowest_rigid < -LINK_TOLERANCE:
            failures.append(f"{name}: a link {-lowest_rigid * 1000:.1f} mm below the table top")
        if through_table:
            failures.append(f"{name}: through the table: {sorted(set(through_table))}")
    assert u.data.warning.number.sum() == 0, u.data.warning.number
    env.close()
    assert not failures, failures


def test_lowest_point_matches_mujoco_distance_to_a_plane() -> None:
    """The reference height above agrees with mj_geomDistance for every geom type we ship."""
    rng = np.random.default_rng(0)
    for robot in ROBOT_NAMES:
        spec = oat_envs.ROBOTS.get_spec(robot).build_spec()
        spec.worldbody.add_geom(name="floor", type=G.mjGEOM_PLANE, size=[0, 0, 1], pos=[0, 0, -1])
        m = spec.compile()
        d = mujoco.MjData(m)
        plane = m.geom("floor").id
        for _ in range(5):
            d.qpos[:] = rng.uniform(-3.0, 3.0, m.nq)
            mujoco.mj_forward(m, d)
            for g in range(m.ngeom):
                if g == plane or not (m.geom_contype[g] or m.geom_conaffinity[g]):
                    continue
                dist = mujoco.mj_geomDistance(m, d, g, plane, 10.0, np.zeros(6)) - 1.0
                assert lowest_point(m, d, g) == pytest.approx(dist, abs=1e-6), (robot, g)


@pytest.mark.parametrize("robot", ROBOT_NAMES)
def test_out_of_box_actions_act_as_their_clipped_copy(robot: str) -> None:
    """Stepping a wild action gives exactly the state of stepping np.clip(action) instead."""
    a_env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    b_env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    a_env.reset(seed=2)
    b_env.reset(seed=2)
    space = a_env.action_space
    rng = np.random.default_rng(3)
    for _ in range(10):
        wild = space.sample().astype(np.float64)  # a valid rotation
        wild[:3] += rng.normal(0.0, 5.0, 3)  # metres outside the workspace
        wild[9:] += rng.normal(0.0, 5.0, wild.shape[0] - 9)  # hand beyond its ctrlrange
        assert not space.contains(wild.astype(np.float32))
        obs_a, *_ = a_env.step(wild)
        obs_b, *_ = b_env.step(np.clip(wild, space.low, space.high))
        np.testing.assert_array_equal(obs_a["agent_pos"], obs_b["agent_pos"])
    a_env.close()
    b_env.close()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_is_a_clear_error_and_changes_nothing(bad: float) -> None:
    env = gym.make(oat_envs.ENV_IDS["Stack"])
    u = env.unwrapped
    env.reset(seed=0)
    action = u.layout.pack(*u.ee_pose(), u.robot.grasp.open_ctrl)
    action[1] = bad
    qpos, t = u.data.qpos.copy(), u.data.time
    with pytest.raises(ValueError, match=r"non-finite entries \['wrist_y'\]"):
        env.step(action)
    np.testing.assert_array_equal(u.data.qpos, qpos)
    assert u.data.time == t
    action[1] = 0.0
    obs, *_ = env.step(action)  # still usable
    assert np.all(np.isfinite(obs["agent_pos"]))
    env.close()


@pytest.mark.parametrize(
    "robot", [r for r in ROBOT_NAMES if oat_envs.ROBOTS.get_spec(r).ik_fingers_above_table]
)
def test_ik_hand_is_the_open_hand_and_its_fingers_are_kept_above_the_table(robot: str) -> None:
    """The IK model's rigid hand stands where the simulated hand's bodies are at the open ctrl
    (the full model's kinematics, its hand joints set), and the table limit covers its fingers."""
    env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    u = env.unwrapped
    r, m = u.robot, u.model
    d = mujoco.MjData(m)
    d.qpos[:] = u._home_qpos
    hand_q = np.asarray(r.hand_q_matrix) @ r.grasp.open_ctrl + r.hand_q_offset
    for name, q in zip(r.hand_joint_names, hand_q, strict=True):
        d.qpos[m.joint(name).qposadr[0]] = q
    mujoco.mj_kinematics(m, d)
    ik = u.ik
    ik.fk(np.asarray(r.home_arm_q))
    ik_d = ik.configuration.data
    _, fingers = _robot_geoms(u)
    finger_bodies = {m.body(m.geom_bodyid[g]).name for g in fingers}
    for b in finger_bodies:
        np.testing.assert_allclose(ik_d.xpos[ik.model.body(b).id], d.xpos[m.body(b).id], atol=1e-9)
        np.testing.assert_allclose(
            ik_d.xmat[ik.model.body(b).id], d.xmat[m.body(b).id], atol=1e-9, err_msg=b
        )
    limited = {ik.model.body(ik.model.geom_bodyid[g]).name for g in ik.table_limit.geoms}
    assert finger_bodies <= limited
    env.close()


HOME_CLEARANCE = 0.05  # m: every robot geom this far above the table top at home


@pytest.mark.parametrize("robot", ROBOT_NAMES)
def test_home_keeps_the_whole_hand_clear_of_the_table_over_its_joint_range(robot: str) -> None:
    """At the home arm q, whatever the hand's joints (each joint's range ends, all joints at
    one end, and random draws inside the ranges; MuJoCo FK), no geom of the robot comes within
    HOME_CLEARANCE of the table top: a home in the grasp orientation (the dexterous hands')
    tilts the fingers down, and the robot must not start an episode touching the table."""
    env = gym.make(oat_envs.ENV_IDS["Stack"], robot=robot)
    u = env.unwrapped
    m = u.model
    d = mujoco.MjData(m)
    rigid, fingers = _robot_geoms(u)
    arm = {m.joint(n).id for n in u.robot.arm_joint_names}
    hand = [
        j for j in range(m.njnt) if j not in arm and m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE
    ]
    adr = np.array([m.jnt_qposadr[j] for j in hand])
    lo, hi = m.jnt_range[hand, 0], m.jnt_range[hand, 1]
    rng = np.random.default_rng(0)
    draws = [lo, hi, *rng.uniform(lo, hi, (100, len(hand)))]
    for k in range(len(hand)):  # one joint at each end of its range, the others mid-range
        for end in (lo, hi):
            q = (lo + hi) / 2
            q[k] = end[k]
            draws.append(q)
    lowest = np.inf
    for q in draws:
        d.qpos[:] = u._home_qpos
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        lowest = min(lowest, min(lowest_point(m, d, g) for g in rigid + fingers))
    env.close()
    assert lowest >= HOME_CLEARANCE, f"{robot}: a geom {lowest * 1000:.0f} mm above the table"
