"""Robot registry: `ROBOTS[name] -> RobotSpec` (see README.md in this folder)."""

from __future__ import annotations

from oat_envs.robots import (
    bimanual_ur5e_2f85,
    jaco_three_finger,
    ur5e_2f85,
    ur5e_allegro,
    ur5e_leap,
    ur5e_shadow,
)
from oat_envs.robots.bimanual_spec import ArmMount, BimanualSpec
from oat_envs.robots.spec import KEYPOINTS, GraspProfile, RobotRegistry, RobotSpec

DEFAULT_ROBOT = "ur5e_2f85"

ROBOTS = RobotRegistry(
    {
        "ur5e_2f85": ur5e_2f85.make,
        "ur5e_shadow": ur5e_shadow.make,
        "jaco_three_finger": jaco_three_finger.make,
        "ur5e_allegro": ur5e_allegro.make,
        "ur5e_leap": ur5e_leap.make,
    }
)

DEFAULT_BIMANUAL_ROBOT = "bimanual_ur5e_2f85"

BIMANUAL_ROBOTS = RobotRegistry({"bimanual_ur5e_2f85": bimanual_ur5e_2f85.make})
"""Multi-arm set-ups: `BIMANUAL_ROBOTS[name] -> BimanualSpec` (each arm a `RobotSpec`)."""

__all__ = [
    "ArmMount",
    "BIMANUAL_ROBOTS",
    "BimanualSpec",
    "DEFAULT_BIMANUAL_ROBOT",
    "DEFAULT_ROBOT",
    "KEYPOINTS",
    "ROBOTS",
    "GraspProfile",
    "RobotRegistry",
    "RobotSpec",
]
