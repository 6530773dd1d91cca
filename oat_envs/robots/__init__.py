"""Robot registry: `ROBOTS[name] -> RobotSpec` (see README.md in this folder)."""

from __future__ import annotations

from oat_envs.robots import ur5e_2f85
from oat_envs.robots.spec import KEYPOINTS, GraspProfile, RobotRegistry, RobotSpec

DEFAULT_ROBOT = "ur5e_2f85"

ROBOTS = RobotRegistry(
    {
        "ur5e_2f85": ur5e_2f85.make,
    }
)

__all__ = ["DEFAULT_ROBOT", "KEYPOINTS", "ROBOTS", "GraspProfile", "RobotRegistry", "RobotSpec"]
