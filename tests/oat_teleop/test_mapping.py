import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mink.lie import SO3
from oat_method_helpers import random_rotation

from oat_teleop.mapping import PLACEMENTS, CameraToRobotMapping, MappingConfig, base_R_camera_for
from oat_teleop.types import WristPose


@pytest.mark.parametrize("placement", sorted(PLACEMENTS))
def test_placements_are_rotations(placement):
    r = base_R_camera_for(placement)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_front_webcam_directions():
    """Laptop webcam facing the operator: hand towards the screen = robot forward (+x), hand up
    (image up, -y_cam) = robot up, hand to the operator's left (image right) = robot +y."""
    m = CameraToRobotMapping(MappingConfig.for_placement("front"))
    h0 = WristPose([0.0, 0.0, 0.5], np.eye(3))
    m.engage(h0, [0.4, 0.0, 0.3], np.eye(3))
    pos, _ = m.map(WristPose([0.0, 0.0, 0.4], np.eye(3)))  # closer to the camera
    np.testing.assert_allclose(pos, [0.5, 0.0, 0.3], atol=1e-12)
    pos, _ = m.map(WristPose([0.0, -0.1, 0.5], np.eye(3)))  # up in the image
    np.testing.assert_allclose(pos, [0.4, 0.0, 0.4], atol=1e-12)
    pos, _ = m.map(WristPose([0.1, 0.0, 0.5], np.eye(3)))
    np.testing.assert_allclose(pos, [0.4, 0.1, 0.3], atol=1e-12)


def test_below_camera_directions():
    m = CameraToRobotMapping(MappingConfig.for_placement("below", position_scale=2.0))
    m.engage(WristPose([0.0, 0.0, 0.4], np.eye(3)), np.zeros(3), np.eye(3))
    pos, _ = m.map(WristPose([0.0, 0.0, 0.5], np.eye(3)))  # further from a camera below = up
    np.testing.assert_allclose(pos, [0.0, 0.0, 0.2], atol=1e-12)
    pos, _ = m.map(WristPose([0.0, -0.05, 0.4], np.eye(3)))  # image top = forward
    np.testing.assert_allclose(pos, [0.1, 0.0, 0.0], atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(sorted(PLACEMENTS)))
def test_relative_motion_and_rotation_increments(seed, placement):
    rng = np.random.default_rng(seed)
    b = base_R_camera_for(placement)
    m = CameraToRobotMapping(MappingConfig.for_placement(placement, position_scale=1.5))
    h0 = WristPose(rng.normal(size=3), random_rotation(rng))
    r0 = random_rotation(rng)
    p0 = rng.normal(size=3)
    m.engage(h0, p0, r0)
    pos, rot = m.map(h0)  # no motion since engaging: the robot stays exactly where it was
    np.testing.assert_allclose(pos, p0, atol=1e-9)
    np.testing.assert_allclose(rot, r0, atol=1e-9)
    d = random_rotation(rng, 1.0)
    dp = rng.normal(size=3) * 0.1
    h1 = WristPose(h0.position + dp, d @ h0.rotation)
    pos, rot = m.map(h1)
    np.testing.assert_allclose(pos, p0 + 1.5 * b @ dp, atol=1e-9)
    np.testing.assert_allclose(rot, b @ d @ b.T @ r0, atol=1e-9)
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)


def test_rotation_scale_and_clutch():
    m = CameraToRobotMapping(MappingConfig(rotation_scale=0.5))
    with pytest.raises(RuntimeError, match="disengaged"):
        m.map(WristPose(np.zeros(3), np.eye(3)))
    m.engage(WristPose(np.zeros(3), np.eye(3)), np.zeros(3), np.eye(3))
    turn = SO3.exp(np.array([0.0, 0.0, 0.8])).as_matrix()
    _, rot = m.map(WristPose(np.zeros(3), turn))
    angle = np.linalg.norm(SO3.from_matrix(rot).log())
    assert angle == pytest.approx(0.4)
    assert m.engaged and m.robot_anchor is not None
    m.disengage()
    assert not m.engaged and m.robot_anchor is None
    with pytest.raises(ValueError, match="placement"):
        MappingConfig.for_placement("ceiling")
    with pytest.raises(ValueError, match="det"):
        MappingConfig(base_R_camera=tuple(map(tuple, -np.eye(3))))
