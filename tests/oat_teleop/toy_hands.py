"""Test fixture: small stand-in robot hands (MuJoCo models) with the conventions of `oat_envs`.

They let the retargeter be tested on hands other than the shipped robots'. Same
conventions as `oat_envs.ROBOTS[name].hand_model()`: hand-only model, base at the world origin
(world frame = robot end-effector frame), +z from the palm towards the fingertips, +x out of the
palm (grasping side), +y = z x x (a gripper closes along y), exactly one joint per hand action,
sites named like the real hands'. These are kinematic sketches, not models of real products.
"""

from __future__ import annotations

import mujoco
import numpy as np

_HEADER = '<mujoco model="{name}"><compiler angle="radian"/><worldbody>'
_FOOTER = "</worldbody></mujoco>"


def _finger(
    name: str,
    base: tuple[float, float, float],
    lengths: tuple[float, ...],
    flex_range: tuple[float, float],
    abduction: bool,
    mid_site: bool,
    axis: str = "0 1 0",
) -> str:
    """MJCF for a serial finger along +z from `base`, flexing about `axis` towards +x."""
    xml = f'<body name="{name}_0" pos="{base[0]} {base[1]} {base[2]}">'
    if abduction:
        xml += f'<joint name="{name}_abd" type="hinge" axis="1 0 0" range="-0.35 0.35"/>'
    close = "</body>"
    for k, length in enumerate(lengths):
        if k > 0:
            xml += f'<body name="{name}_{k}" pos="0 0 {lengths[k - 1]}">'
            close += "</body>"
        lo, hi = flex_range
        xml += f'<joint name="{name}_j{k}" type="hinge" axis="{axis}" range="{lo} {hi}"/>'
        xml += (
            f'<geom type="capsule" size="0.008" fromto="0 0 0 0 0 {length}" '
            f'contype="0" conaffinity="0"/>'
        )
        if mid_site and k == len(lengths) - 2:
            xml += f'<site name="{name}_mid" pos="0 0 {length}"/>'
    xml += f'<site name="{name}_tip" pos="0 0 {lengths[-1]}"/>'
    return xml + close


def toy_gripper() -> mujoco.MjModel:
    """Parallel gripper with 1 slide joint q [m] in [0, 0.085]: the pad gap is 0.085 - q (a
    kinematic tree cannot couple two pads to one joint, so the right pad is fixed and the left
    one slides; sites `left_pad`, `right_pad`)."""
    xml = _HEADER.format(name="toy_gripper")
    xml += (
        '<body name="palm"><geom type="box" size="0.02 0.05 0.02" contype="0" conaffinity="0"/>'
        '<site name="right_pad" pos="0 -0.0425 0.12"/>'
        '<body name="left_finger">'
        '<joint name="finger" type="slide" axis="0 -1 0" range="0 0.085"/>'
        '<geom type="box" size="0.01 0.005 0.02" pos="0 0.0425 0.12" contype="0" '
        'conaffinity="0"/>'
        '<site name="left_pad" pos="0 0.0425 0.12"/></body></body>'
    )
    return mujoco.MjModel.from_xml_string(xml + _FOOTER)


def toy_three_finger() -> mujoco.MjModel:
    """Three fingers, 2 hinge joints each (6): thumb on the +y side (where a right human
    hand's thumb maps), index and pinky on -y; sites `thumb_tip`, `index_tip`, `pinky_tip`."""
    xml = _HEADER.format(name="toy_three_finger")
    xml += '<body name="palm"><geom type="box" size="0.02 0.04 0.03" contype="0" conaffinity="0"/>'
    # thumb flexes towards -y (across to the fingers), the fingers towards +y
    xml += _finger("thumb", (0.01, 0.03, 0.05), (0.045, 0.035), (-0.2, 1.3), False, False, "1 0 0")
    xml += _finger(
        "index", (0.01, -0.03, 0.06), (0.045, 0.035), (-0.2, 1.3), False, False, "-1 0 0"
    )
    xml += _finger(
        "pinky", (-0.015, -0.03, 0.06), (0.045, 0.035), (-0.2, 1.3), False, False, "-1 0 0"
    )
    xml += "</body>"
    return mujoco.MjModel.from_xml_string(xml + _FOOTER)


def toy_five_finger() -> mujoco.MjModel:
    """Five fingers: four with abduction + 3 flexion joints, a thumb with abduction + 3 flexion
    (20 joints); sites `<finger>_tip` and `<finger>_mid` for thumb, index, middle, ring,
    little."""
    xml = _HEADER.format(name="toy_five_finger")
    xml += '<body name="palm"><geom type="box" size="0.01 0.045 0.05" contype="0" conaffinity="0"/>'
    lengths = (0.045, 0.026, 0.022)
    for name, y in (("index", 0.033), ("middle", 0.011), ("ring", -0.011), ("little", -0.033)):
        xml += _finger(name, (0.0, y, 0.095), lengths, (-0.2, 1.6), True, True)
    # the thumb sits low on the +y side and flexes across the palm (towards +x and -y)
    xml += (
        '<body name="thumb_base" pos="0.015 0.035 0.03">'
        + _finger(
            "thumb", (0.0, 0.0, 0.0), (0.045, 0.032, 0.027), (-0.3, 1.2), True, True, "0.6 0.8 0"
        )
        + "</body>"
    )
    xml += "</body>"
    return mujoco.MjModel.from_xml_string(xml + _FOOTER)


TOY_HANDS = {
    "parallel_gripper": toy_gripper,
    "three_finger": toy_three_finger,
    "five_finger": toy_five_finger,
}


def random_q(model: mujoco.MjModel, rng: np.random.Generator, margin: float = 0.05) -> np.ndarray:
    """(nq,) uniform joint positions inside the limits, `margin` (fraction) away from them."""
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    span = hi - lo
    return rng.uniform(lo + margin * span, hi - margin * span)
