"""Robot specs: registry, hand models, keypoints, frame conventions and hand maps."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from oat_envs.robots import KEYPOINTS, ROBOTS
from oat_envs.robots.spec import END_EFFECTORS

ROBOT_NAMES = tuple(ROBOTS)


def test_registry_names_and_unknown_robot() -> None:
    assert set(ROBOTS) >= {
        "ur5e_2f85",
        "ur5e_shadow",
        "jaco_three_finger",
        "ur5e_allegro",
        "ur5e_leap",
    }
    with pytest.raises(KeyError, match="valid robots.*ur5e_2f85"):
        ROBOTS["kuka_allegro"]
    with pytest.raises(ValueError, match="valid robots.*jaco_three_finger"):
        ROBOTS.get_spec("kuka_allegro")


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_spec_consistent_with_models(name: str) -> None:
    r = ROBOTS[name]
    assert r.end_effector in END_EFFECTORS
    m = r.robot_model()
    layout = r.action_layout
    assert layout.size == 9 + len(r.hand_actuator_names)
    for a, lo, hi in zip(layout.hand_names, layout.hand_low, layout.hand_high, strict=True):
        np.testing.assert_allclose(m.actuator(a).ctrlrange, [lo, hi])
    for j in r.arm_joint_names + r.hand_joint_names:
        m.joint(j)  # raises KeyError when missing
    h = r.hand_model()
    assert h.njnt == h.nq == r.n_hand_q
    sites = {h.site(i).name for i in range(h.nsite)}
    required = {"parallel_gripper": 2, "three_finger": 3, "four_finger": 8, "five_finger": 10}[
        r.end_effector
    ]
    assert set(KEYPOINTS[r.end_effector][:required]) <= sites
    assert len(r.licence_files) >= 1
    for f in r.licence_files:
        assert Path(f).is_file(), f


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_hand_model_matches_robot_and_frame_convention(name: str) -> None:
    """Keypoints in hand_model() equal those of the full robot expressed in the ee frame."""
    r = ROBOTS[name]
    m, h = r.robot_model(), r.hand_model()
    d, dh = mujoco.MjData(m), mujoco.MjData(h)
    rng = np.random.default_rng(0)
    lo = np.asarray(r.action_layout.hand_low)
    hi = np.asarray(r.action_layout.hand_high)
    kp = [s for s in r.keypoint_sites if s in {h.site(i).name for i in range(h.nsite)}]
    ee = m.site(r.ee_site).id
    for ctrl in (lo, hi, rng.uniform(lo, hi)):
        q = r.hand_q_from_ctrl(ctrl)
        np.testing.assert_allclose(r.hand_ctrl_from_q(q), ctrl, atol=1e-9)
        dh.qpos[:] = q
        mujoco.mj_kinematics(h, dh)
        d.qpos[:] = 0.0
        d.qpos[[m.joint(j).qposadr[0] for j in r.arm_joint_names]] = r.home_arm_q
        d.qpos[[m.joint(j).qposadr[0] for j in r.hand_joint_names]] = q
        mujoco.mj_kinematics(m, d)
        if r.end_effector == "parallel_gripper":
            continue  # closed chain: checked against the simulated linkage below
        p, rot = d.site_xpos[ee], d.site_xmat[ee].reshape(3, 3)
        prefix = r.ee_site.rsplit("/", 1)[0] + "/" if "/" in r.ee_site else "hand/"
        for s in kp:
            local = rot.T @ (d.site_xpos[m.site(prefix + s).id] - p)
            np.testing.assert_allclose(dh.site_xpos[h.site(s).id], local, atol=1e-6)
    # Convention: fingertips lie along +z (approach) from the ee origin, thumb towards +y.
    dh.qpos[:] = r.hand_q_from_ctrl(lo)
    mujoco.mj_kinematics(h, dh)
    # (the thumb may point sideways at its limits, e.g. the Allegro's: only its side is checked)
    tips = [s for s in kp if (s.endswith("tip") or s.endswith("pad")) and s != "thumb_tip"]
    for s in tips:
        assert dh.site_xpos[h.site(s).id][2] > 0.08, s
    if "thumb_tip" in kp:
        assert dh.site_xpos[h.site("thumb_tip").id][1] > 0.02


def test_2f85_open_chain_stand_in_follows_the_linkage() -> None:
    """The stand-in's pad sites are <= 3 mm from the simulated 2F-85's over its range."""
    r = ROBOTS["ur5e_2f85"]
    m = r.robot_model()
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    h = r.hand_model()
    dh = mujoco.MjData(h)
    arm_adr = [m.joint(j).qposadr[0] for j in r.arm_joint_names]
    act = m.actuator(r.hand_actuator_names[0]).id
    ee = m.site(r.ee_site).id
    worst = 0.0
    for ctrl in (0.0, 60.0, 128.0, 200.0, 250.0):
        mujoco.mj_resetData(m, d)
        d.qpos[arm_adr] = r.home_arm_q
        d.ctrl[:6] = r.home_arm_q
        d.ctrl[act] = ctrl
        for _ in range(1500):
            mujoco.mj_step(m, d)
        p, rot = d.site_xpos[ee], d.site_xmat[ee].reshape(3, 3)
        dh.qpos[:] = r.hand_q_from_ctrl([ctrl])
        mujoco.mj_kinematics(h, dh)
        for side in ("left_pad", "right_pad"):
            sim = rot.T @ (d.site_xpos[m.site(f"gripper/{side}").id] - p)
            worst = max(worst, float(np.linalg.norm(sim - dh.site_xpos[h.site(side).id])))
    assert worst <= 0.003, worst
    # Closing line along y: the pads are mirror images across the xz plane.
    dh.qpos[:] = r.hand_q_from_ctrl([0.0])
    mujoco.mj_kinematics(h, dh)
    lp, rp = dh.site_xpos[h.site("left_pad").id], dh.site_xpos[h.site("right_pad").id]
    np.testing.assert_allclose(lp * [1, -1, 1], rp, atol=1e-9)
    assert abs(lp[1] - rp[1]) > 0.08  # open: ~ 85 mm stroke between pad centres + pads


def test_hand_maps_reject_wrong_sizes() -> None:
    r = ROBOTS["ur5e_2f85"]
    with pytest.raises(ValueError, match="fingers_actuator"):
        r.hand_q_from_ctrl([1.0, 2.0])
    with pytest.raises(ValueError, match="right_driver_joint"):
        r.hand_ctrl_from_q([0.1])
