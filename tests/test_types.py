"""The shared value types: validation, 6D rotations and the action layout."""

import numpy as np
import pytest
from mink.lie import SO3

from oat_teleop.types import (
    ActionLayout,
    CameraIntrinsics,
    HandFrame,
    TeleopCommand,
    matrix_from_rot6,
    rot6_from_matrix,
)


def _random_rotations(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(n, 4))
    return [SO3(wxyz=q / np.linalg.norm(q)).as_matrix() for q in quats]


def test_rot6_round_trip_is_exact():
    for r in _random_rotations(50):
        back = matrix_from_rot6(rot6_from_matrix(r))
        np.testing.assert_allclose(back, r, atol=1e-12)


def test_rot6_gram_schmidt_orthonormalises_a_perturbed_input():
    rng = np.random.default_rng(1)
    for r in _random_rotations(20, seed=2):
        noisy = rot6_from_matrix(r) * 3.0 + rng.normal(0, 1e-3, 6)
        m = matrix_from_rot6(noisy)
        np.testing.assert_allclose(m.T @ m, np.eye(3), atol=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-12)
        # The first column keeps its direction exactly.
        np.testing.assert_allclose(m[:, 0], noisy[:3] / np.linalg.norm(noisy[:3]), atol=1e-12)


@pytest.mark.parametrize(
    "bad",
    [np.zeros(6), np.array([1, 0, 0, 2, 0, 0.0]), np.array([1e-6, 0, 0, 0, 1, 0.0])],
    ids=["zero", "parallel", "tiny-column"],
)
def test_degenerate_rot6_is_rejected(bad):
    with pytest.raises(ValueError, match="degenerate"):
        matrix_from_rot6(bad)


def test_action_layout_pack_unpack_and_names():
    layout = ActionLayout(hand_names=("fingers",), hand_low=(0.0,), hand_high=(255.0,))
    assert layout.size == 10 and len(layout.names) == 10
    assert layout.names[:3] == ["wrist_x", "wrist_y", "wrist_z"] and layout.names[-1] == "fingers"
    r = _random_rotations(1)[0]
    a = layout.pack([0.1, -0.2, 0.3], r, [42.0])
    pos, rot, hand = layout.unpack(a)
    np.testing.assert_allclose(pos, [0.1, -0.2, 0.3])
    np.testing.assert_allclose(rot, r, atol=1e-12)
    np.testing.assert_allclose(hand, [42.0])


def test_action_layout_rejects_bad_actions_naming_the_layout():
    layout = ActionLayout(hand_names=("fingers",), hand_low=(0.0,), hand_high=(255.0,))
    with pytest.raises(ValueError, match="wrist_x"):
        layout.unpack(np.zeros(7))
    a = layout.pack(np.zeros(3), np.eye(3), [0.0])
    a[9] = np.nan
    with pytest.raises(ValueError, match="fingers"):
        layout.unpack(a)
    with pytest.raises(ValueError, match="hand targets"):
        layout.pack(np.zeros(3), np.eye(3), [0.0, 1.0])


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
