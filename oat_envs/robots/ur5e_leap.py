"""UR5e arm (Menagerie) + the LEAP Hand, right (Menagerie's MJCF, MIT).

The hand file is vendored in `assets/leap_hand/` (boxes only: Menagerie's visual meshes are not
needed and its two fingertip meshes are replaced by fitted boxes, see the file's header). Four
fingers with four joints each, 16 position servos; hand q = hand ctrl (identity map). Thumb
`th`, index `if`, middle `mf`, ring `rf`.

Palm frame of the model: the fingers point along +x, curl towards -z, the thumb sits on +y, the
palm's base (the wrist) is at x = -0.1 m: the ee frame is the palm frame turned -90 deg about y
(ee z = palm x, ee x = -palm z), its origin the centre of the palm's base.
"""

from __future__ import annotations

import sys

import mujoco
import numpy as np

from oat_envs.robots import vendored
from oat_envs.robots.spec import RobotSpec

NAME = "ur5e_leap"
DESCRIPTION = "UR5e arm with the LEAP Hand (four fingers, 16 actuators)"
MIN_TCP_HEIGHT = 0.0225  # m
ASSET = "leap_hand"
FINGERS = {"index": "if", "middle": "mf", "ring": "rf"}
HAND_JOINTS = tuple(f"{f}_{j}" for f in FINGERS.values() for j in ("mcp", "rot", "pip", "dip")) + (
    "th_cmc",
    "th_axl",
    "th_mcp",
    "th_ipl",
)
HAND_ACTUATORS = tuple(f"{j}_act" for j in HAND_JOINTS)
PALM_IN_EE = ((-0.011, 0.04, 0.1), (np.sqrt(0.5), 0.0, -np.sqrt(0.5), 0.0))
# keypoints: near the end of the fingertip pad; the middle phalanx's centre
KEYPOINTS = {
    **{f"{n}_tip": (f"{p}_ds", (0.0, -0.042, 0.0145)) for n, p in FINGERS.items()},
    "thumb_tip": ("th_ds", (0.0, -0.054, -0.0145)),
    **{f"{n}_mid": (f"{p}_md", (0.0, -0.018, 0.015)) for n, p in FINGERS.items()},
    "thumb_mid": ("th_px", (0.0, 0.023, -0.015)),
}

# Expert grasp: as the Allegro's (`ur5e_allegro.py`), designed by FK least squares with the cube
# (4.5 cm) and the table in the loop: the thumb against the index + middle tips, the ring finger
# curled away, the palm turned down; PINCH closes the tips to 6 cm apart (squeeze ~1 cm), the
# rigid palm and the UR5e wrist stay >= 1 cm above the table at the grasp height.
RING_AWAY = dict(rf_mcp=2.2, rf_pip=1.8, rf_dip=1.2)
PREGRASP = dict(
    RING_AWAY, if_mcp=0.661, if_rot=0.142, if_pip=0.457, if_dip=0.701, mf_mcp=0.664,
    mf_rot=-0.113, mf_pip=0.501, mf_dip=0.747, th_cmc=0.706, th_axl=1.385, th_mcp=0.927,
    th_ipl=0.286,
)  # fmt: skip
PINCH = dict(
    RING_AWAY, if_mcp=0.773, if_rot=0.162, if_pip=0.547, if_dip=0.764, mf_mcp=0.824,
    mf_rot=-0.141, mf_pip=0.583, mf_dip=0.783, th_cmc=0.838, th_axl=1.083, th_mcp=0.873,
    th_ipl=0.213,
)  # fmt: skip
# TakeKnife: the same pinch closed to 4 cm between the tips (the handle is 2.5 cm thick)
KNIFE_PINCH = dict(
    RING_AWAY, if_mcp=0.856, if_rot=0.108, if_pip=0.575, if_dip=0.762, mf_mcp=0.899,
    mf_rot=-0.188, mf_pip=0.588, mf_dip=0.767, th_cmc=0.989, th_axl=0.903, th_mcp=0.827,
    th_ipl=0.132,
)  # fmt: skip
PINCH_CENTRE = (0.1203, 0.0333, 0.0854)
PINCH_ROTVEC = (0.8984, -1.2456, 1.0541)
RELEASE = PREGRASP
FINGER_GAIN = 5.0  # x Menagerie's kp 3 N m/rad, so that a pinch holds a cube
ARMATURE = 0.001  # kg m^2 per joint (the servos' rotor inertia; Menagerie has none)
_GRIP = vendored.grip_edit(FINGER_GAIN, ("tip", "thumb_tip"), ARMATURE)


def _edit(spec: mujoco.MjSpec) -> None:
    """Stiffer servos, rubber tips, servo armature (the 3 g thumb base otherwise spins up under
    random actions: MuJoCo's BADQVEL) and MuJoCo's default contact softness (Menagerie's
    near-rigid solref 0.0001 / solimp 0.999 are below what the scene's 2 ms step resolves)."""
    for g in spec.geoms:
        g.solref = np.array([0.02, 1.0])
        g.solimp = np.array([0.9, 0.95, 0.001, 0.5, 2.0])
    _GRIP(spec)


def hand(on_flange: bool) -> mujoco.MjSpec:
    return vendored.mounted_hand(ASSET, *PALM_IN_EE, KEYPOINTS, on_flange, edit=_edit)


def make() -> RobotSpec:
    return vendored.spec_of_module(sys.modules[__name__])
