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
MIN_TCP_HEIGHT = 0.0225  # m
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
    RING_AWAY, ffj0=-0.357, ffj1=0.758, ffj2=0.48, ffj3=0.457, mfj0=-0.104, mfj1=0.655,
    mfj2=0.806, mfj3=0.737, thj0=0.737, thj1=0.729, thj2=0.562, thj3=0.814,
)  # fmt: skip
PINCH = dict(
    RING_AWAY, ffj0=-0.062, ffj1=0.667, ffj2=0.752, ffj3=0.699, mfj0=0.135, mfj1=0.707,
    mfj2=0.82, mfj3=0.754, thj0=0.938, thj1=0.627, thj2=0.701, thj3=0.759,
)  # fmt: skip
# TakeKnife: the same pinch closed to 4 cm between the tips (the handle is 2.5 cm thick)
KNIFE_PINCH = dict(
    RING_AWAY, ffj0=-0.029, ffj1=0.718, ffj2=0.807, ffj3=0.728, mfj0=0.165, mfj1=0.770,
    mfj2=0.881, mfj3=0.783, thj0=1.108, thj1=0.398, thj2=0.773, thj3=0.491,
)  # fmt: skip
PINCH_CENTRE = (0.0941, 0.0348, 0.1106)
PINCH_ROTVEC = (1.0311, -1.3789, 1.0297)
# Letting go: only the thumb goes back to its pre-grasp; the fingers keep the pinch (opening them
# too while the cube sits on cube B flings it off the stack: 1/20 Stack with RELEASE = PREGRASP)
RELEASE = PINCH | {j: PREGRASP[j] for j in ("thj0", "thj1", "thj2", "thj3")}
# Home in the grasp orientation (issue 12): PINCH_ROTVEC at the expert's home yaw, the pinch
# centre where the UR5e home puts it (arm q from the env's IK from UR5E_HOME), so that the
# synthetic operator turns its wrist little to grasp. Tried before the IK re-seed (oat_envs/ik.py)
# and not shipped then: after "far (10, 10, 10)" and "behind, low" of
# tests/oat_envs/test_robustness.py the IK ended at wrist 1's home +- pi limit, 14 cm off home;
# a posture cost of 0.1 freed it but spoiled the experts (benchmarks/README.md, "Grasp-oriented
# homes"). With the re-seed the command comes home from every sequence (`benchmarks/grasp_home.py`).
HOME_ARM_Q = (-1.9457, -0.896, 0.73, 0.2681, -0.4816, -0.055)
FINGER_GAIN = 4.0  # x Menagerie's kp 10 N m/rad, so that a pinch holds a cube
# Finger torque: no limit. Menagerie's model has no forcerange (nor gear) on its servos, and no
# Wonik spec sheet or manual giving the joint torque could be read through the search tool
# (2026-12-23: the V3/V4 user manuals are indexed by their first page only), so no value is set
# rather than a guessed one. The close is bounded by geometry instead: the synthetic person's
# closed pinch retargets to the expert's closed aperture (6 cm thumb -> index/middle tips, ~1 cm
# into the cube; `benchmarks/fit_human_pinch.py`), not through the cube (issue 12: the
# uncapped 2.8 cm close threw the cube at 2.6 m/s).
EDIT = vendored.grip_edit(FINGER_GAIN, ())


def hand(on_flange: bool) -> mujoco.MjSpec:
    return vendored.mounted_hand(ASSET, *PALM_IN_EE, KEYPOINTS, on_flange, edit=EDIT)


def make() -> RobotSpec:
    return vendored.spec_of_module(sys.modules[__name__])
