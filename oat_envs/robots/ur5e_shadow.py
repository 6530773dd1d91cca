"""UR5e arm (Menagerie) + the Shadow Dexterous Hand (OpenAI's MJCF from gymnasium-robotics).

Changes to the hand model (made in code, the package files are loaded in place):
- the forearm is dropped (the arm is the forearm) and the two wrist joints are removed (the
  arm's wrist does their job); the hand is mounted at the UR5e flange;
- each finger's distal joint (J0, coupled to J1 by a tendon on the real hand) is removed, so the
  distal phalanx is rigid with the middle one: one joint per actuator, 18 in all, and the
  hand q equals the hand ctrl (identity map);
- names lose their "robot0:" prefix (e.g. joint `hand/FFJ3`, actuator `hand/A_FFJ3`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from oat_envs.action import ArmActionLayout
from oat_envs.robots import assets
from oat_envs.robots.spec import GraspProfile, RobotSpec, enable_gravcomp
from oat_envs.robots.ur5e_2f85 import (
    UR5E_ACTUATORS,
    UR5E_JOINTS,
    UR5E_VEL_LIMITS,
    ur5e_arm_spec,
)

# Actuated joints, in the model's actuator order (wrist and distal joints removed).
HAND_JOINTS = (
    "FFJ3", "FFJ2", "FFJ1",
    "MFJ3", "MFJ2", "MFJ1",
    "RFJ3", "RFJ2", "RFJ1",
    "LFJ4", "LFJ3", "LFJ2", "LFJ1",
    "THJ4", "THJ3", "THJ2", "THJ1", "THJ0",
)  # fmt: skip
# ee frame in the palm frame: z along the fingers, x out of the palm (= -y_palm).
EE_QUAT_IN_PALM = (np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5))
FINGER_GAIN = 5.0  # x the model's position gains
FINGER_FORCE = 2.0  # x the model's force ranges
WRIST_IN_FLANGE = 0.01  # m, wrist body origin beyond the flange
KEYPOINTS = {
    "thumb": ("thdistal", "thmiddle"),
    "index": ("ffdistal", "ffmiddle"),
    "middle": ("mfdistal", "mfmiddle"),
    "ring": ("rfdistal", "rfmiddle"),
    "little": ("lfdistal", "lfmiddle"),
}
TIP_POS = {"thumb": (0.0, 0.0, 0.0275)}  # distal-body frame [m]; other fingers (0 0 0.026)
MID_POS = (0.0, 0.0, 0.0125)  # middle phalanx centre, middle-body frame [m]


# Expert grasp: a pinch between the thumb and the index + middle fingers, palm turned down.
# Found with the hand model (FK least squares): PREGRASP leaves 9 cm between the thumb tip and
# the index/middle tips around PINCH_CENTRE (ee frame [m]); PINCH closes them onto it. The
# pinch axis is ~(0.70, -0.71, 0) in the ee frame. PINCH_ROTVEC orients the hand (ee frame in
# the grasp frame) so that the axis is horizontal and the world's down direction is
# (0.60, 0.62, 0.50) in the ee frame: the pinch centre is within 2 mm of the hand's lowest
# point and the wrist 11 cm above it. For the knife, KNIFE_ROTVEC (down = (0.72, 0.68, 0.17),
# palm turned further down) grasps the low handle better (measured: benchmarks/bench_envs.py).
PREGRASP = dict(
    FFJ3=-0.35, FFJ2=1.13, FFJ1=0.77, MFJ3=0.35, MFJ2=1.24, MFJ1=0.76, RFJ2=1.24, RFJ1=0.76,
    LFJ2=1.24, LFJ1=0.76, THJ4=-0.84, THJ3=0.11, THJ2=-0.17, THJ1=0.09, THJ0=-1.31,
)  # fmt: skip
PINCH = dict(
    FFJ3=0.28, FFJ2=0.89, FFJ1=1.42, MFJ3=0.17, MFJ2=0.95, MFJ1=1.41, RFJ2=0.95, RFJ1=1.41,
    LFJ2=0.95, LFJ1=1.41, THJ4=0.29, THJ3=1.06, THJ2=0.19, THJ1=-0.25, THJ0=-0.78,
)  # fmt: skip
# Letting go: the fingers keep the pinch, the thumb swings back to its pre-grasp pose.
RELEASE = dict(PINCH, THJ4=-0.84, THJ3=0.11, THJ2=-0.17, THJ1=0.09, THJ0=-1.31)
PINCH_CENTRE = (0.058, 0.05, 0.095)
PINCH_ROTVEC = (1.1985, 0.5093, 2.0758)
# Home in the grasp orientation (issue 12): PINCH_ROTVEC at the UR5e home's grasp yaw, the pinch
# centre where the UR5e home puts it, the elbow-up IK solution, with the IK keeping the open
# fingers above the table (`ik_fingers_above_table`, else the little finger goes through it in
# "upside down, low"). Not shipped before the IK re-seed (oat_envs/ik.py): after the action-box
# corners the IK ended at a joint's home +- pi limit, a local minimum off home
# (benchmarks/README.md, "Grasp-oriented homes"); with it the command comes home from every
# sequence of tests/oat_envs/test_robustness.py (`benchmarks/grasp_home.py`).
HOME_ARM_Q = (-1.8382, -1.0497, 0.8286, -0.3703, -1.1124, -0.5148)
KNIFE_ROTVEC = (1.5986, 0.6358, 1.9058)


def _load_hand() -> mujoco.MjSpec:
    d = assets.shadow_hand_dir()
    xml = f"""
<mujoco model="shadow_hand">
  <compiler angle="radian" meshdir="{d / "stls" / "hand"}" texturedir="{d / "textures"}"/>
  <include file="{d / "hand" / "shared.xml"}"/>
  <asset><include file="{d / "hand" / "shared_asset.xml"}"/></asset>
  <worldbody><include file="{d / "hand" / "robot.xml"}"/></worldbody>
</mujoco>"""
    return mujoco.MjSpec.from_string(xml)


def _strip(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """Remove forearm, wrist and distal joints, tendons, sensors; rename 'robot0:*'."""
    # Size hints the parent would only warn about when attaching (auto-sized instead).
    for attr in ("njmax", "nconmax", "nstack") + tuple(
        f"nuser_{k}" for k in ("jnt", "site", "tendon", "actuator", "sensor")
    ):
        setattr(spec, attr, -1)
    for s in list(spec.sensors):
        spec.delete(s)
    for t in list(spec.tendons):
        spec.delete(t)
    for key in list(spec.keys):
        spec.delete(key)
    for tex in list(spec.textures):
        if tex.type == mujoco.mjtTexture.mjTEXTURE_SKYBOX:  # keep the scene's own background
            spec.delete(tex)
    removed = {"robot0:WRJ1", "robot0:WRJ0"} | {f"robot0:{f}J0" for f in ("FF", "MF", "RF", "LF")}
    for a in list(spec.actuators):
        if a.target in removed:
            spec.delete(a)
    for j in list(spec.joints):
        if j.name in removed:
            spec.delete(j)
    for g in list(spec.geoms):
        if g.name in ("robot0:V_forearm", "robot0:C_forearm"):
            spec.delete(g)
    for p in spec.pairs:
        p.geomname1 = p.geomname1.replace("robot0:", "")
        p.geomname2 = p.geomname2.replace("robot0:", "")
    for a in spec.actuators:
        a.target = a.target.replace("robot0:", "")
        # Stiffer finger servos than OpenAI's (kp 1 N m/rad) so that a pinch holds a cube.
        a.gainprm[0] *= FINGER_GAIN
        a.biasprm[1] *= FINGER_GAIN
        a.forcerange = np.asarray(a.forcerange) * FINGER_FORCE
    for group in (spec.bodies, spec.joints, spec.geoms, spec.sites, spec.actuators):
        for el in group:
            if el.name:
                el.name = el.name.replace("robot0:", "").replace("hand mount", "hand_mount")
    mount = spec.body("hand_mount")
    mount.pos = np.zeros(3)
    mount.quat = np.array([1.0, 0.0, 0.0, 0.0])
    mount.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # drop the file's euler
    forearm = spec.body("forearm")
    forearm.pos = np.array([0.0, 0.0, WRIST_IN_FLANGE - 0.256])
    forearm.mass = 0.05
    forearm.inertia = np.array([1e-5, 1e-5, 1e-5])
    forearm.ipos = np.zeros(3)
    spec.body("hand_mount").mass = 0.05
    for name, (distal, middle) in KEYPOINTS.items():
        spec.body(distal).add_site(
            name=f"{name}_tip", pos=list(TIP_POS.get(name, (0.0, 0.0, 0.026))), size=[0.004, 0, 0]
        )
        spec.body(middle).add_site(name=f"{name}_mid", pos=list(MID_POS), size=[0.004, 0, 0])
    spec.body("palm").add_site(name="ee_site", quat=list(EE_QUAT_IN_PALM), group=4)
    return spec


def _build_robot() -> mujoco.MjSpec:
    arm = ur5e_arm_spec()
    hand = _strip(_load_hand())
    enable_gravcomp(hand.body("hand_mount"))
    arm.attach(hand, site=arm.site("attachment_site"), prefix="hand/")
    return arm


def _build_hand() -> mujoco.MjSpec:
    """The hand alone, its world frame = the ee (palm) frame."""
    spec = _strip(_load_hand())
    spec.modelname = "shadow_hand"
    for a in list(spec.actuators):
        spec.delete(a)
    # Place the mount so that the palm frame rotated by EE_QUAT_IN_PALM is the world frame:
    # palm origin = mount origin + (0, 0, WRIST_IN_FLANGE + 0.034) along the mount's z.
    q_inv = np.zeros(4)
    mujoco.mju_negQuat(q_inv, np.asarray(EE_QUAT_IN_PALM))
    mount = spec.body("hand_mount")
    mount.quat = q_inv
    mount.pos = np.array([0.0, 0.0, -(WRIST_IN_FLANGE + 0.034)])
    spec.option.gravity = np.zeros(3)
    return spec


def _act(j: str) -> str:
    return f"hand/A_{j}"


def make() -> RobotSpec:
    lic = assets.licence_files()
    hand = _build_hand().compile()
    lo, hi = [], []
    for j in HAND_JOINTS:
        r = hand.joint(j).range
        lo.append(float(r[0]))
        hi.append(float(r[1]))
    n = len(HAND_JOINTS)
    ctrl = dict.fromkeys(HAND_JOINTS, 0.0)
    open_ctrl = dict(ctrl, **PREGRASP)
    close_ctrl = dict(ctrl, **PINCH)
    return RobotSpec(
        name="ur5e_shadow",
        end_effector="five_finger",
        action_layout=ArmActionLayout(
            hand_names=tuple(_act(j) for j in HAND_JOINTS), hand_low=tuple(lo), hand_high=tuple(hi)
        ),
        ee_site="hand/ee_site",
        arm_joint_names=UR5E_JOINTS,
        arm_actuator_names=UR5E_ACTUATORS,
        hand_joint_names=tuple(f"hand/{j}" for j in HAND_JOINTS),
        hand_actuator_names=tuple(_act(j) for j in HAND_JOINTS),
        home_arm_q=HOME_ARM_Q,
        ik_fingers_above_table=True,
        hand_q_matrix=tuple(tuple(float(i == k) for k in range(n)) for i in range(n)),
        hand_q_offset=(0.0,) * n,
        keypoint_sites=tuple(f"{f}_{k}" for k in ("tip", "mid") for f in KEYPOINTS),
        grasp=GraspProfile(
            open_ctrl=tuple(open_ctrl[j] for j in HAND_JOINTS),
            close_ctrl=tuple(close_ctrl[j] for j in HAND_JOINTS),
            tcp_offset=PINCH_CENTRE,
            grasp_rotvec=PINCH_ROTVEC,
            task_grasp_rotvec=(("TakeKnife", KNIFE_ROTVEC),),
            close_time=0.8,
            release_ctrl=tuple(dict(ctrl, **RELEASE)[j] for j in HAND_JOINTS),
            min_tcp_height=0.024,
        ),
        licence_files=(str(lic["ur5e"]), str(lic["shadow_hand"])),
        build_spec=_build_robot,
        build_hand_spec=_build_hand,
        arm_joint_velocity_limits=UR5E_VEL_LIMITS,
        description="UR5e arm with the Shadow Dexterous Hand (five fingers, 18 actuators)",
        wrist_camera=((-0.02, -0.12, 0.0), PINCH_CENTRE),
    )
