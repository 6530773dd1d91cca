"""Hands vendored in `oat_envs/robots/assets/<hand>/` (model file + its LICENSE), on the UR5e.

A vendored hand file holds the hand alone, its root body (`palm`) at the origin. It is mounted
in a `hand_mount` body whose frame is the end-effector frame (see README.md: +z to the
fingertips, +x out of the palm, thumb towards +y), with the palm placed by `palm_pos` /
`palm_quat` in that frame. The robot attaches `hand_mount` at the UR5e flange turned like the
2F-85 (`EE_QUAT_IN_FLANGE`), so every UR5e robot has the same ee orientation at home.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

from oat_envs.action import ArmActionLayout
from oat_envs.robots import assets
from oat_envs.robots.spec import KEYPOINTS, GraspProfile, RobotSpec, enable_gravcomp
from oat_envs.robots.ur5e_2f85 import (
    EE_QUAT_IN_MOUNT,
    UR5E_ACTUATORS,
    UR5E_HOME,
    UR5E_JOINTS,
    UR5E_VEL_LIMITS,
    ur5e_arm_spec,
)

ASSETS = Path(__file__).resolve().parent / "assets"
EE_QUAT_IN_FLANGE = tuple(np.asarray(EE_QUAT_IN_MOUNT) / np.linalg.norm(EE_QUAT_IN_MOUNT))


def asset_path(hand: str, name: str) -> Path:
    """A vendored file, e.g. asset_path("wonik_allegro", "right_hand.xml")."""
    p = ASSETS / hand / name
    if not p.is_file():
        raise RuntimeError(f"vendored model file {p} is missing; restore it with `git checkout`")
    return p


def licence_file(hand: str) -> str:
    return str(asset_path(hand, "LICENSE"))


def ur5e_licence() -> str:
    """The UR5e's licence file (Menagerie, shipped with the installed model)."""
    return str(assets.licence_files()["ur5e"])


TIP_FRICTION = (1.5, 0.005, 0.0001)  # rubber fingertips: sliding, torsional, rolling


def grip_edit(
    gain: float, tip_classes: Sequence[str], armature: float = 0.0
) -> Callable[[mujoco.MjSpec], None]:
    """An `edit` for `mounted_hand`: servo gains x `gain` (so that a pinch holds a cube),
    rubber fingertips (the geoms of `tip_classes` get TIP_FRICTION) and `armature` [kg m^2]
    on every hand joint (the servos' rotor inertia)."""

    def edit(spec: mujoco.MjSpec) -> None:
        for a in spec.actuators:
            a.gainprm[0] *= gain
            a.biasprm[1] *= gain
        for g in spec.geoms:
            if g.classname.name in tip_classes:
                g.friction = np.asarray(TIP_FRICTION)
        if armature:
            for j in spec.joints:
                j.armature = armature

    return edit


def _compose(pos_a, quat_a, pos_b, quat_b) -> tuple[np.ndarray, np.ndarray]:
    """Pose a * b (positions [m], quaternions w x y z)."""
    pos, quat = np.zeros(3), np.zeros(4)
    mujoco.mju_rotVecQuat(pos, np.asarray(pos_b, float), np.asarray(quat_a, float))
    mujoco.mju_mulQuat(quat, np.asarray(quat_a, float), np.asarray(quat_b, float))
    return pos + np.asarray(pos_a, float), quat


def mounted_hand(
    hand: str,
    palm_pos: Sequence[float],
    palm_quat: Sequence[float],
    keypoints: dict[str, tuple[str, Sequence[float]]],
    on_flange: bool,
    edit: Callable[[mujoco.MjSpec], None] | None = None,
) -> mujoco.MjSpec:
    """The vendored hand with its palm at (palm_pos, palm_quat) in the ee frame, an `ee_site`
    and keypoint sites; the root frame is the UR5e flange (`on_flange`) or the ee frame.

    keypoints: site name -> (body, position in the body frame [m]); `edit` changes the spec
    first (actuator gains, contact parameters).
    """
    spec = mujoco.MjSpec.from_file(str(asset_path(hand, "right_hand.xml")))
    if edit is not None:
        edit(spec)
    for site, (body, pos) in keypoints.items():
        spec.body(body).add_site(name=site, pos=list(pos), size=[0.004, 0, 0], group=4)
    palm = spec.body("palm")
    inv_pos, inv_quat = np.zeros(3), np.zeros(4)
    mujoco.mju_negPose(inv_pos, inv_quat, np.asarray(palm_pos, float), np.asarray(palm_quat, float))
    palm.add_site(name="ee_site", pos=inv_pos.tolist(), quat=inv_quat.tolist(), group=4)
    pos, quat = np.asarray(palm_pos, float), np.asarray(palm_quat, float)
    if on_flange:
        pos, quat = _compose(np.zeros(3), EE_QUAT_IN_FLANGE, pos, quat)
    palm.pos, palm.quat = pos, quat
    palm.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
    return spec


def build_on_ur5e(hand_spec: Callable[[bool], mujoco.MjSpec]) -> mujoco.MjSpec:
    """The UR5e with the hand (`hand_spec(on_flange=True)`) attached at its flange (prefix
    `hand/`), gravity compensated."""
    arm = ur5e_arm_spec()
    # as for the 2F-85: a fingertip pinch creeps (the cube slides out within a second) with
    # MuJoCo's default pyramidal cone and impratio 1; the options live on the parent spec
    arm.option.impratio = 10.0
    arm.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    hand = hand_spec(True)
    enable_gravcomp(hand.body("palm"))
    arm.attach(hand, site=arm.site("attachment_site"), prefix="hand/")
    return arm


def hand_only(hand_spec: Callable[[bool], mujoco.MjSpec], name: str) -> mujoco.MjSpec:
    """The hand alone for FK (`hand_spec(on_flange=False)`): world frame = ee frame, no
    actuators, no gravity."""
    spec = hand_spec(False)
    spec.modelname = name
    for a in list(spec.actuators):
        spec.delete(a)
    spec.option.gravity = np.zeros(3)
    return spec


def four_finger_spec(
    name: str,
    hand_spec: Callable[[bool], mujoco.MjSpec],
    joints: Sequence[str],
    actuators: Sequence[str],
    grasp: dict,
    description: str,
    licence: str,
    home_arm_q: tuple[float, ...] = UR5E_HOME,
) -> RobotSpec:
    """The RobotSpec of a UR5e + vendored four-finger hand (hand q = ctrl, one servo per
    joint, keypoints `KEYPOINTS["four_finger"]`); `grasp` holds the GraspProfile fields, with
    `open_ctrl` / `close_ctrl` / `release_ctrl` as {joint: angle} (others 0, clipped to range);
    `home_arm_q` the arm's home (a module's `HOME_ARM_Q`, else the UR5e's)."""
    hand = hand_only(hand_spec, name).compile()
    lo = tuple(float(hand.joint(j).range[0]) for j in joints)
    hi = tuple(float(hand.joint(j).range[1]) for j in joints)
    n = len(joints)

    def ctrl(pose: dict[str, float]) -> tuple[float, ...]:
        q = dict.fromkeys(joints, 0.0) | pose
        return tuple(float(min(max(q[j], a), b)) for j, a, b in zip(joints, lo, hi, strict=True))

    g = dict(grasp)
    for key in ("open_ctrl", "close_ctrl", "release_ctrl"):
        if key in g:
            g[key] = ctrl(g[key])
    g["task_close_ctrl"] = tuple((task, ctrl(pose)) for task, pose in g.get("task_close_ctrl", ()))
    names = tuple(f"hand/{a}" for a in actuators)
    return RobotSpec(
        name=name,
        end_effector="four_finger",
        action_layout=ArmActionLayout(hand_names=names, hand_low=lo, hand_high=hi),
        ee_site="hand/ee_site",
        arm_joint_names=UR5E_JOINTS,
        arm_actuator_names=UR5E_ACTUATORS,
        hand_joint_names=tuple(f"hand/{j}" for j in joints),
        hand_actuator_names=names,
        home_arm_q=home_arm_q,
        hand_q_matrix=tuple(tuple(float(i == k) for k in range(n)) for i in range(n)),
        hand_q_offset=(0.0,) * n,
        keypoint_sites=KEYPOINTS["four_finger"],
        grasp=GraspProfile(**g),
        licence_files=(ur5e_licence(), licence),
        build_spec=lambda: build_on_ur5e(hand_spec),
        build_hand_spec=lambda: hand_only(hand_spec, name),
        arm_joint_velocity_limits=UR5E_VEL_LIMITS,
        description=description,
        wrist_camera=((-0.10, 0.0, 0.0), tuple(g["tcp_offset"])),
        ik_fingers_above_table=True,
    )


def spec_of_module(module: ModuleType) -> RobotSpec:
    """`four_finger_spec` from a robot module's constants: NAME, ASSET, DESCRIPTION,
    HAND_JOINTS, HAND_ACTUATORS, PREGRASP, PINCH, KNIFE_PINCH (TakeKnife's close), RELEASE,
    PINCH_CENTRE, PINCH_ROTVEC, MIN_TCP_HEIGHT, optionally HOME_ARM_Q, and its `hand(on_flange)`
    builder."""
    m = module
    grasp = dict(
        open_ctrl=m.PREGRASP,
        close_ctrl=m.PINCH,
        release_ctrl=m.RELEASE,
        task_close_ctrl=(("TakeKnife", m.KNIFE_PINCH),),
        tcp_offset=m.PINCH_CENTRE,
        grasp_rotvec=m.PINCH_ROTVEC,
        close_time=0.8,
        min_tcp_height=m.MIN_TCP_HEIGHT,
    )
    licence = licence_file(m.ASSET)
    return four_finger_spec(
        m.NAME,
        m.hand,
        m.HAND_JOINTS,
        m.HAND_ACTUATORS,
        grasp,
        m.DESCRIPTION,
        licence,
        home_arm_q=getattr(m, "HOME_ARM_Q", UR5E_HOME),
    )
