"""The teleop value types: validation of frames, poses, commands and intrinsics."""

import numpy as np
import pytest

from oat_teleop.types import CameraIntrinsics, HandFrame, TeleopCommand


def test_intrinsics_projection_and_default_guess():
    k = CameraIntrinsics.default_guess(640, 480)
    assert (k.fx, k.cx, k.cy) == (300.0, 320.0, 240.0)
    uv = k.project(np.array([[0.1, -0.05, 0.5]]))
    np.testing.assert_allclose(uv, [[320 + 300 * 0.2, 240 - 300 * 0.1]])
    assert CameraIntrinsics.from_dict(k.to_dict()) == k
    with pytest.raises(ValueError, match="positive"):
        CameraIntrinsics(0.0, 1.0, 0, 0, 10, 10)


def test_hand_frame_validates_shapes_nan_and_wrist_origin():
    l2 = np.zeros((21, 2))
    l3 = np.zeros((21, 3))
    HandFrame(0.0, l2, l3, "right", 0.9, (640, 480))
    with pytest.raises(ValueError, match=r"\(21, 2\)"):
        HandFrame(0.0, np.zeros((20, 2)), l3, "right", 0.9, (640, 480))
    bad = l2.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        HandFrame(0.0, bad, l3, "right", 0.9, (640, 480))
    shifted = l3 + 0.01
    with pytest.raises(ValueError, match="wrist-relative"):
        HandFrame(0.0, l2, shifted, "right", 0.9, (640, 480))
    with pytest.raises(ValueError, match="handedness"):
        HandFrame(0.0, l2, l3, "both", 0.9, (640, 480))


def test_teleop_command_never_holds_nan():
    with pytest.raises(ValueError, match="NaN"):
        TeleopCommand(np.array([0, np.nan, 0]), np.eye(3), np.zeros(1), True)
