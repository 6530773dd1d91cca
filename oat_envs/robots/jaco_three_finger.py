"""Kinova Jaco arm + its three-finger hand (dm_control's models, Apache-2.0).

dm_control ships the kinematics and meshes without actuators; we add position servos (arm:
kp 500/150 N m/rad, fingers: kp 8 N m/rad) and gravity compensation. Finger 1 is the thumb
(`thumb_tip`), finger 2 `index_tip`, finger 3 `pinky_tip`. Each finger has one joint (the
distal link is rigid in this model), so the hand q equals the hand ctrl (identity map).
"""

from __future__ import annotations

import mujoco
import numpy as np

from oat_envs.action import ArmActionLayout
from oat_envs.robots import assets
from oat_envs.robots.spec import GraspProfile, RobotSpec, add_position_actuator, enable_gravcomp

ARM_JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
ARM_ACTUATORS = tuple(f"joint_{i}_act" for i in range(1, 7))
FINGER_JOINTS = ("hand/finger_1", "hand/finger_2", "hand/finger_3")
FINGER_ACTUATORS = ("hand/finger_1_act", "hand/finger_2_act", "hand/finger_3_act")
FINGER_RANGE = (0.15, 1.35)  # rad, the model's joint range
# Found with mink: ee 0.45 m in front of the base, 0.35 m up, pointing down (see README).
HOME = (0.1379, 2.5057, 4.8231, 0.2551, -0.9612, 0.3928)
VEL_LIMITS = (1.5,) * 6  # rad/s
# ee frame in the hand's attachment frame: fingers along +z, thumb towards +y (a -90 deg yaw).
EE_QUAT_IN_ATTACH = (np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5))
TIP_IN_DISTAL = (0.046, -0.008, 0.0)  # m, fingertip point in a distal link's frame
MID_IN_PROXIMAL = (0.044, -0.003, 0.0)  # m, the finger's middle joint (distal link origin)
KEYPOINT_FINGERS = {"thumb": 1, "index": 2, "pinky": 3}


def _hand_body_quat_ee() -> list[float]:
    """ee orientation expressed in the `hand` body frame (whose quat is 0 .707 .707 0)."""
    q_hand = np.array([0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0])
    q_inv = np.zeros(4)
    mujoco.mju_negQuat(q_inv, q_hand)
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q_inv, np.asarray(EE_QUAT_IN_ATTACH))
    return out.tolist()


def _hand_spec(with_actuators: bool) -> mujoco.MjSpec:
    hand = mujoco.MjSpec.from_file(str(assets.kinova_dir() / "jaco_hand.xml"))
    for name, i in KEYPOINT_FINGERS.items():
        hand.body(f"b_finger_tip_{i}").add_site(
            name=f"{name}_tip", pos=list(TIP_IN_DISTAL), size=[0.004, 0, 0], group=4
        )
        hand.body(f"b_finger_{i}").add_site(
            name=f"{name}_mid", pos=list(MID_IN_PROXIMAL), size=[0.004, 0, 0], group=4
        )
    if with_actuators:
        for j in range(1, 4):
            add_position_actuator(
                hand,
                f"finger_{j}_act",
                f"finger_{j}",
                kp=8.0,
                kv=0.0,
                ctrlrange=FINGER_RANGE,
                forcerange=(-3.0, 3.0),
            )
    return hand


def _build_robot() -> mujoco.MjSpec:
    arm = mujoco.MjSpec.from_file(str(assets.kinova_dir() / "jaco_arm.xml"))
    for i, name in enumerate(ARM_JOINTS):
        kp = 500.0 if i < 3 else 150.0
        add_position_actuator(
            arm,
            ARM_ACTUATORS[i],
            name,
            kp=kp,
            kv=0.1 * kp,
            ctrlrange=(-7.0, 7.0),
            forcerange=(-40.0, 40.0) if i < 3 else (-15.0, 15.0),
        )
        j = arm.joint(name)
        j.damping = np.array([1.0, 0.0, 0.0])
        # dm_control's 1-2 N m joint friction leaves a 4-7 mrad servo dead band; the real arm's
        # controller compensates, so keep only a little.
        j.frictionloss = 0.1
    enable_gravcomp(arm.body("b_base"))
    hand = _hand_spec(with_actuators=True)
    enable_gravcomp(hand.body("hand"))
    arm.attach(hand, site=arm.site("wristsite"), prefix="hand/")
    arm.body("hand/hand").add_site(name="ee_site", quat=_hand_body_quat_ee(), group=4)
    return arm


def _build_hand() -> mujoco.MjSpec:
    """The hand alone, its world frame = the ee frame (the `hand` body re-oriented)."""
    spec = _hand_spec(with_actuators=False)
    spec.modelname = "jaco_three_finger_hand"
    # ee frame = attachment frame rotated by EE_QUAT_IN_ATTACH: pre-rotate by the inverse.
    q_inv = np.zeros(4)
    mujoco.mju_negQuat(q_inv, np.asarray(EE_QUAT_IN_ATTACH))
    body = spec.body("hand")
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q_inv, np.asarray(body.quat, dtype=float))
    body.quat = out
    spec.option.gravity = np.zeros(3)
    return spec


def make() -> RobotSpec:
    lic = assets.licence_files()
    n = len(FINGER_ACTUATORS)
    return RobotSpec(
        name="jaco_three_finger",
        end_effector="three_finger",
        action_layout=ArmActionLayout(
            hand_names=FINGER_ACTUATORS,
            hand_low=(FINGER_RANGE[0],) * n,
            hand_high=(FINGER_RANGE[1],) * n,
        ),
        ee_site="ee_site",
        arm_joint_names=ARM_JOINTS,
        arm_actuator_names=ARM_ACTUATORS,
        hand_joint_names=FINGER_JOINTS,
        hand_actuator_names=FINGER_ACTUATORS,
        home_arm_q=HOME,
        hand_q_matrix=tuple(tuple(float(i == k) for k in range(n)) for i in range(n)),
        hand_q_offset=(0.0,) * n,
        keypoint_sites=(
            "thumb_tip",
            "index_tip",
            "pinky_tip",
            "thumb_mid",
            "index_mid",
            "pinky_mid",
        ),
        grasp=GraspProfile(
            open_ctrl=(0.2,) * n,
            close_ctrl=(1.3,) * n,
            tcp_offset=(0.0, 0.0, 0.17),
            close_time=0.8,
        ),
        licence_files=(str(lic.get("kinova_jaco", "dm_control LICENSE")),),
        build_spec=_build_robot,
        build_hand_spec=_build_hand,
        arm_joint_velocity_limits=VEL_LIMITS,
        description="Kinova Jaco arm with the Kinova three-finger hand (dm_control)",
        wrist_camera=((-0.16, 0.0, 0.06), (0.0, 0.0, 0.24)),
    )
