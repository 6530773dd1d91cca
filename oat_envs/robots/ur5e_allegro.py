"""UR5e arm (Menagerie) + the Wonik Allegro Hand V3, right (Menagerie's MJCF, BSD-2-Clause).

The hand file is vendored in `assets/wonik_allegro/` (primitives only: Menagerie's visual meshes
are not needed, see the file's header). Four fingers with four joints each, 16 position servos;
hand q = hand ctrl (identity map). Thumb `th`, index `ff`, middle `mf`, ring `rf`.

Palm frame of the model: fingers along +z, the fingers curl towards +x, the thumb sits on +y --
already the ee frame's axes; the wrist (the bottom of the palm) is 95 mm below the palm origin.
"""

from __future__ import annotations

import sys

import mujoco

from oat_envs.robots import vendored
from oat_envs.robots.spec import RobotSpec

NAME = "ur5e_allegro"
DESCRIPTION = "UR5e arm with the Wonik Allegro Hand V3 (four fingers, 16 actuators)"
MIN_TCP_HEIGHT = 0.02  # m
ASSET = "wonik_allegro"
FINGERS = {"index": "ff", "middle": "mf", "ring": "rf", "thumb": "th"}
HAND_JOINTS = tuple(f"{f}j{k}" for f in ("ff", "mf", "rf", "th") for k in range(4))
HAND_ACTUATORS = tuple(f"{f}a{k}" for f in ("ff", "mf", "rf", "th") for k in range(4))
PALM_IN_EE = ((0.0, 0.0, 0.095), (1.0, 0.0, 0.0, 0.0))  # the wrist face on the flange
# keypoints: the centre of the fingertip capsule's end cap; the middle phalanx's centre
KEYPOINTS = {
    **{f"{n}_tip": (f"{p}_tip", (0.0, 0.0, 0.029)) for n, p in FINGERS.items() if p != "th"},
    "thumb_tip": ("th_tip", (0.0, 0.0, 0.043)),
    **{f"{n}_mid": (f"{p}_medial", (0.0, 0.0, 0.0192)) for n, p in FINGERS.items() if p != "th"},
    "thumb_mid": ("th_medial", (0.0, 0.0, 0.0257)),
}

# Expert grasp: a pinch between the thumb and the index + middle fingers, the ring finger curled
# away, the palm turned down. Found with the hand model (FK least squares, as for the Shadow
# hand): PREGRASP leaves 11 cm between the thumb tip and the index/middle tips' midpoint around
# PINCH_CENTRE (ee frame [m]); PINCH closes them to 4.5 cm (a 4.5 cm cube plus the two 12 mm
# tip radii, less ~12 mm of squeeze). PINCH_ROTVEC (ee frame in the grasp frame) turns the
# pinch axis horizontal with the hand's lowest point 2.5 cm below the pinch centre.
RING_AWAY = dict(rfj0=0.0, rfj1=1.6, rfj2=1.7, rfj3=1.6)
PREGRASP = dict(
    RING_AWAY, ffj0=-0.416, ffj1=0.565, ffj2=0.647, ffj3=0.635, mfj0=-0.138, mfj1=0.678,
    mfj2=0.782, mfj3=0.714, thj0=0.733, thj1=0.674, thj2=0.548, thj3=0.779,
)  # fmt: skip
PINCH = dict(
    RING_AWAY, ffj0=-0.046, ffj1=0.676, ffj2=0.743, ffj3=0.684, mfj0=0.107, mfj1=0.771,
    mfj2=0.81, mfj3=0.712, thj0=0.899, thj1=0.559, thj2=0.771, thj3=0.792,
)  # fmt: skip
PINCH_CENTRE = (0.091, 0.036, 0.112)
PINCH_ROTVEC = (1.0187, -1.731, 1.0223)
FINGER_GAIN = 4.0  # x Menagerie's kp 10 N m/rad, so that a pinch holds a cube
EDIT = vendored.grip_edit(FINGER_GAIN, ())


def hand(on_flange: bool) -> mujoco.MjSpec:
    return vendored.mounted_hand(ASSET, *PALM_IN_EE, KEYPOINTS, on_flange, edit=EDIT)


def make() -> RobotSpec:
    return vendored.spec_of_module(sys.modules[__name__])
