"""Two UR5e + Robotiq 2F-85 side by side at the table's near edge, both reaching along +x.

The bases are 0.6 m apart (y = -0.3 for `arm0`, on the right as seen from behind the arms;
y = +0.3 for `arm1`); the shared workspace is the table centre. Each arm is the single-arm
`ur5e_2f85` robot, unchanged.
"""

from __future__ import annotations

from oat_envs.robots import ur5e_2f85
from oat_envs.robots.bimanual_spec import ArmMount, BimanualSpec

ARM_SPACING = 0.6  # m between the two bases (along y)


def make() -> BimanualSpec:
    robot = ur5e_2f85.make()
    half = ARM_SPACING / 2
    return BimanualSpec(
        name="bimanual_ur5e_2f85",
        arms=(
            ArmMount("arm0", robot, (0.0, -half, 0.0)),
            ArmMount("arm1", robot, (0.0, half, 0.0)),
        ),
        description="two UR5e arms with Robotiq 2F-85 grippers, side by side (MuJoCo Menagerie)",
    )
