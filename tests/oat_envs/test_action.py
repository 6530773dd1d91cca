"""The env's action layout: 6D rotations, one arm's block, named blocks over several arms."""

import numpy as np
import pytest
from mink.lie import SO3

from oat_envs.action import ActionLayout, ArmActionLayout, matrix_from_rot6, rot6_from_matrix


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
    layout = ArmActionLayout(hand_names=("fingers",), hand_low=(0.0,), hand_high=(255.0,))
    assert layout.size == 10 and len(layout.names) == 10
    assert layout.names[:3] == ["wrist_x", "wrist_y", "wrist_z"] and layout.names[-1] == "fingers"
    r = _random_rotations(1)[0]
    a = layout.pack([0.1, -0.2, 0.3], r, [42.0])
    pos, rot, hand = layout.unpack(a)
    np.testing.assert_allclose(pos, [0.1, -0.2, 0.3])
    np.testing.assert_allclose(rot, r, atol=1e-12)
    np.testing.assert_allclose(hand, [42.0])


def test_action_layout_rejects_bad_actions_naming_the_layout():
    layout = ArmActionLayout(hand_names=("fingers",), hand_low=(0.0,), hand_high=(255.0,))
    with pytest.raises(ValueError, match="wrist_x"):
        layout.unpack(np.zeros(7))
    a = layout.pack(np.zeros(3), np.eye(3), [0.0])
    a[9] = np.nan
    with pytest.raises(ValueError, match="fingers"):
        layout.unpack(a)
    with pytest.raises(ValueError, match="hand targets"):
        layout.pack(np.zeros(3), np.eye(3), [0.0, 1.0])


def test_two_arm_layout_names_blocks_and_round_trip():
    """Two arms with different hands: block slices tile the action, the element names are
    prefixed by arm, and each arm's command comes back from its own block."""
    gripper = ArmActionLayout(("fingers",), (0.0,), (255.0,))
    three = ArmActionLayout(("f1", "f2", "f3"), (0.1,) * 3, (1.3,) * 3)
    layout = ActionLayout((gripper, three))
    assert layout.size == 10 + 12
    assert layout.blocks == {
        "arm0/ee_pos": slice(0, 3),
        "arm0/ee_rot6d": slice(3, 9),
        "arm0/hand": slice(9, 10),
        "arm1/ee_pos": slice(10, 13),
        "arm1/ee_rot6d": slice(13, 19),
        "arm1/hand": slice(19, 22),
    }
    assert layout.names[0] == "arm0.wrist_x" and layout.names[-1] == "arm1.f3"
    assert len(set(layout.names)) == layout.size
    r0, r1 = _random_rotations(2, seed=5)
    cmds = [([0.1, 0.2, 0.3], r0, [200.0]), ([-0.1, 0.0, 0.5], r1, [0.2, 0.4, 1.1])]
    a = layout.pack_arms(cmds)
    # The blocks hold exactly what each arm was given (rot6d = the first two columns).
    np.testing.assert_allclose(a[layout.blocks["arm1/ee_pos"]], [-0.1, 0.0, 0.5])
    np.testing.assert_allclose(a[layout.blocks["arm1/ee_rot6d"]], r1[:, :2].T.reshape(6))
    np.testing.assert_allclose(a[layout.blocks["arm0/hand"]], [200.0])
    for (pos, rot, hand), (p0, r, h0) in zip(layout.unpack_arms(a), cmds, strict=True):
        np.testing.assert_allclose(pos, p0)
        np.testing.assert_allclose(rot, r, atol=1e-12)
        np.testing.assert_allclose(hand, h0)
    low, high = layout.bounds((-1.0, -2.0, -3.0), (1.0, 2.0, 3.0))
    np.testing.assert_allclose(low[19:], [0.1] * 3)
    np.testing.assert_allclose(high[10:13], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="pack_arms"):
        layout.pack(*cmds[0])
    with pytest.raises(ValueError, match="one command per arm"):
        layout.pack_arms(cmds[:1])


def test_single_arm_layout_keeps_the_arm_names_and_calls():
    """One arm: the names are the arm's own (single-arm datasets keep their action names) and
    pack / unpack are the arm's."""
    arm = ArmActionLayout(("fingers",), (0.0,), (255.0,))
    layout = ActionLayout((arm,))
    assert layout.names == arm.names and layout.hand_low == (0.0,)
    r = _random_rotations(1, seed=9)[0]
    np.testing.assert_array_equal(
        layout.pack([0, 0, 0.2], r, [3.0]), arm.pack([0, 0, 0.2], r, [3.0])
    )
    with pytest.raises(ValueError, match="distinct"):
        ActionLayout((arm, arm), arm_names=("left", "left"))
