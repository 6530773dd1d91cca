"""UR5e arm (Menagerie) + Robotiq 2F-85 gripper (Menagerie): the paper's real setup."""

from __future__ import annotations

import mujoco
import numpy as np

from oat_envs.action import ArmActionLayout
from oat_envs.robots import assets
from oat_envs.robots.spec import GraspProfile, RobotSpec, enable_gravcomp

UR5E_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
UR5E_ACTUATORS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
# Home: the Menagerie keyframe (hand pointing down, in front of the base).
UR5E_HOME = (-1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
UR5E_VEL_LIMITS = (np.pi, np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)  # rad/s (UR spec)

# The 2F-85 pad centre (pad body frame) and the fitted open-chain stand-in for its four-bar:
# each pad centre moves on a circle about an axis parallel to the base x axis; its angle is
# the driver angle + PAD_PHI0. Fitted to the full simulated linkage over 0..255 (max error
# 0.15 mm; re-checked in tests/oat_envs/test_robots.py).
PAD_SITE_POS = (0.0, -0.0026, 0.01875)
PAD_CENTRE_YZ = (0.00946139, 0.08568054)  # m, in the 2F-85 `base` body frame
PAD_RADIUS = 0.05835917  # m
PAD_PHI0 = 0.87872963  # rad
DRIVER_PER_CTRL = 0.00313421  # rad per ctrl unit (steady state, no contact)
DRIVER_OFFSET = 0.00260609  # rad
BASE_IN_EE_Z = 0.0108  # 2F-85 `base` origin along ee z (mount 7 mm + 3.8 mm) [m]
EE_QUAT_IN_MOUNT = (1.0, 0.0, 0.0, -1.0)  # ee frame = the 2F-85 `base` frame orientation


def ur5e_arm_spec() -> mujoco.MjSpec:
    """The Menagerie UR5e, its base turned so that home reaches along +x; gravity compensated."""
    spec = mujoco.MjSpec.from_file(str(assets.ur5e_xml()))
    base = spec.body("base")
    # Menagerie's base quat is (0 0 0 -1) (home reaches along +y); rotate it by -90 deg about z.
    base.quat = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])
    enable_gravcomp(base)
    for light in list(spec.lights):
        spec.delete(light)
    for key in list(spec.keys):
        spec.delete(key)
    return spec


def _build_robot() -> mujoco.MjSpec:
    arm = ur5e_arm_spec()
    hand = mujoco.MjSpec.from_file(str(assets.robotiq_2f85_xml()))
    for side in ("left", "right"):
        hand.body(f"{side}_pad").add_site(
            name=f"{side}_pad", pos=list(PAD_SITE_POS), size=[0.004, 0, 0], group=4
        )
    enable_gravcomp(hand.body("base_mount"))
    # Attaching keeps the parent's solver options: set what the 2F-85 needs on the parent.
    arm.option.impratio = 10.0
    arm.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    arm.attach(hand, site=arm.site("attachment_site"), prefix="gripper/")
    arm.body("gripper/base_mount").add_site(
        name="ee_site", pos=[0.0, 0.0, -0.007], quat=list(EE_QUAT_IN_MOUNT), group=4
    )
    # Each side's driver and spring link (two parallel bars of the four-bar, both hinged on
    # the base) have overlapping bounding boxes at every opening, so the broad phase hands
    # their two convex meshes to the narrow phase at every substep, yet they never touch
    # (none in 2 x 300 expert and 2 x 150 random-action steps): excluded like Menagerie's
    # other linkage pairs, ~5 % of the physics step (benchmarks/README.md, env step).
    for side in ("left", "right"):
        arm.add_exclude(bodyname1=f"gripper/{side}_driver", bodyname2=f"gripper/{side}_spring_link")
    return arm


def _build_hand() -> mujoco.MjSpec:
    """Open-chain stand-in of the 2F-85 in the ee frame: one hinge per pad (see README)."""
    spec = mujoco.MjSpec()
    spec.modelname = "robotiq_2f85_hand"
    spec.compiler.degree = False  # MjSpec's default is degrees: the ranges below are radians
    base = spec.worldbody.add_body(name="base", pos=[0, 0, BASE_IN_EE_Z])
    base.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.04, 0.03], pos=[0, 0, 0.03])
    cy, cz = PAD_CENTRE_YZ
    for side, sign in (("right", 1.0), ("left", -1.0)):
        body = base.add_body(name=f"{side}_finger", pos=[0.0, sign * cy, cz])
        body.add_joint(
            name=f"{side}_driver_joint",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[sign, 0.0, 0.0],
            range=[0.0, 0.8],
        )
        y0 = sign * PAD_RADIUS * np.cos(PAD_PHI0)
        z0 = PAD_RADIUS * np.sin(PAD_PHI0)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.011, 0.004, 0.019], pos=[0, y0, z0])
        body.add_site(name=f"{side}_pad", pos=[0.0, y0, z0], size=[0.004, 0, 0])
    return spec


def make() -> RobotSpec:
    lic = assets.licence_files()
    return RobotSpec(
        name="ur5e_2f85",
        end_effector="parallel_gripper",
        action_layout=ArmActionLayout(
            hand_names=("gripper/fingers_actuator",), hand_low=(0.0,), hand_high=(255.0,)
        ),
        ee_site="ee_site",
        arm_joint_names=UR5E_JOINTS,
        arm_actuator_names=UR5E_ACTUATORS,
        hand_joint_names=("gripper/right_driver_joint", "gripper/left_driver_joint"),
        hand_actuator_names=("gripper/fingers_actuator",),
        home_arm_q=UR5E_HOME,
        hand_q_matrix=((DRIVER_PER_CTRL,), (DRIVER_PER_CTRL,)),
        hand_q_offset=(DRIVER_OFFSET, DRIVER_OFFSET),
        keypoint_sites=("left_pad", "right_pad"),
        grasp=GraspProfile(
            open_ctrl=(0.0,),
            close_ctrl=(255.0,),
            tcp_offset=(0.0, 0.0, 0.150),
            close_time=0.6,
        ),
        licence_files=(str(lic["ur5e"]), str(lic["robotiq_2f85"])),
        build_spec=_build_robot,
        build_hand_spec=_build_hand,
        arm_joint_velocity_limits=UR5E_VEL_LIMITS,
        description="UR5e arm with a Robotiq 2F-85 parallel gripper (MuJoCo Menagerie)",
    )
