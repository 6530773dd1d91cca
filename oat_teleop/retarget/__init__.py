"""Hand retargeting (paper Eq. 1), one config per robot hand.

- `config`: `RetargetConfig` / `VectorMatch`, loaded and validated from `configs/<robot>.yaml`
  (`load_config(robot_name)` or a path); `RetargetConfig.build(hand_model, ctrl_from_q)`
  returns the retargeter;
- `kinematics`: `HandKinematics`, site positions and analytic site Jacobians of a hand model;
- `solver`: `HandRetargeter`, the bounded Levenberg-Marquardt solve of Eq. 1 per frame.

    rt = load_config("ur5e_shadow").build(ROBOTS["ur5e_shadow"].hand_model(),
                                          ROBOTS["ur5e_shadow"].hand_ctrl_from_q)
    ctrl = rt.retarget(frame.landmarks_3d, wrist.rotation, frame.handedness)
"""

from oat_teleop.retarget.config import (
    BASE,
    DEFAULT_ROBOT_R_HUMAN,
    RetargetConfig,
    VectorMatch,
    load_config,
    shipped_configs,
)
from oat_teleop.retarget.kinematics import HandKinematics
from oat_teleop.retarget.solver import HandRetargeter, RetargetStats

__all__ = [
    "BASE",
    "DEFAULT_ROBOT_R_HUMAN",
    "HandKinematics",
    "HandRetargeter",
    "RetargetConfig",
    "RetargetStats",
    "VectorMatch",
    "load_config",
    "shipped_configs",
]
