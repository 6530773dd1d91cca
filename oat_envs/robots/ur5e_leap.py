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
MIN_TCP_HEIGHT = 0.03  # m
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

RING_AWAY = dict(rf_mcp=2.2, rf_pip=1.8, rf_dip=1.2)
PREGRASP = dict(RING_AWAY)
PINCH = dict(RING_AWAY, if_mcp=1.0, mf_mcp=1.0, th_cmc=1.0)
PINCH_CENTRE = (0.05, 0.0, 0.14)
PINCH_ROTVEC = (0.0, 0.0, 0.0)
RELEASE = dict(RING_AWAY)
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
