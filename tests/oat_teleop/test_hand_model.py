import numpy as np
import pytest

from oat_teleop.hand_model import HandModel, HandPose, grasp_pose, hand_frame_from_keypoints
from oat_teleop.types import CameraIntrinsics


def test_bone_lengths_are_anthropometric_and_scale():
    kp = HandModel("right").local_keypoints(grasp_pose(0.0))
    assert kp[0] == pytest.approx([0, 0, 0])
    # wrist to middle tip of an open average adult hand: about 0.18-0.19 m
    assert 0.17 < np.linalg.norm(kp[12]) < 0.20
    kp2 = HandModel("right").local_keypoints(grasp_pose(0.0, scale=1.1))
    np.testing.assert_allclose(kp2, 1.1 * kp, atol=1e-12)
    # flexion keeps bone lengths
    kc = HandModel("right").local_keypoints(grasp_pose(1.0))
    for a, b in [(5, 6), (6, 7), (7, 8), (2, 3)]:
        assert np.linalg.norm(kc[b] - kc[a]) == pytest.approx(np.linalg.norm(kp[b] - kp[a]))


def test_grasp_closure_closes_the_pinch_and_curls_towards_the_palm():
    m = HandModel("right")
    d = [
        np.linalg.norm(np.subtract(*m.local_keypoints(grasp_pose(c))[[4, 8]]))
        for c in np.linspace(0, 1, 9)
    ]
    assert d[0] > 0.09 and min(d) < 0.025
    assert all(b < a for a, b in zip(d[:7], d[1:7], strict=False))
    tip = m.local_keypoints(grasp_pose(0.8))[12]
    assert tip[2] > 0.05  # fingers flex towards +z, out of the palm


def test_left_is_mirrored_right():
    pose = grasp_pose(0.4, spread=0.1)
    r = HandModel("right").local_keypoints(pose)
    lft = HandModel("left").local_keypoints(pose)
    np.testing.assert_allclose(lft, r * [1, -1, 1])


def test_keypoints_in_a_frame_and_hand_frame_projection():
    rot = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    pos = np.array([0.01, 0.02, 0.5])
    m = HandModel("right")
    kp = m.keypoints(grasp_pose(0.2), rot, pos)
    np.testing.assert_allclose(kp, m.local_keypoints(grasp_pose(0.2)) @ rot.T + pos)
    cam = CameraIntrinsics(600, 600, 320, 240, 640, 480)
    fr = hand_frame_from_keypoints(kp, cam, "right", t=1.5)
    np.testing.assert_allclose(fr.landmarks_3d[0], 0.0)
    np.testing.assert_allclose(fr.landmarks_2d[0], [600 * 0.01 / 0.5 + 320, 600 * 0.02 / 0.5 + 240])
    with pytest.raises(ValueError, match="in front of the camera"):
        hand_frame_from_keypoints(kp - [0, 0, 1.0], cam, "right")


def test_bad_pose_parameters_are_rejected():
    with pytest.raises(ValueError, match="flexion"):
        HandPose(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="thumb_opposition"):
        HandPose(thumb_opposition=2.0)
    with pytest.raises(ValueError, match="closure"):
        grasp_pose(1.5)
    with pytest.raises(ValueError, match="handedness"):
        HandModel("both")


def test_pinch_closes_thumb_to_index_with_ring_and_little_curled_away():
    from oat_teleop.hand_model import human_grasp, pinch_pose

    m = HandModel("right")
    d = [
        np.linalg.norm(np.subtract(*m.local_keypoints(pinch_pose(c))[[4, 8]]))
        for c in np.linspace(0, 1, 9)
    ]
    assert d[0] > 0.08 and d[-1] < 0.025  # pre-shaped aperture -> closed pinch
    assert all(b < a for a, b in zip(d, d[1:], strict=False))
    kp = m.local_keypoints(pinch_pose(0.0))
    # ring and little tips curled back towards the palm: nearer the wrist than their MCPs' reach
    for tip, mcp in ((16, 13), (20, 17)):
        assert np.linalg.norm(kp[tip]) < np.linalg.norm(kp[mcp]) + 0.03
    # the index is pre-bent (not the flat open hand): its tip is off the palm plane
    assert kp[8][2] > 0.03
    np.testing.assert_allclose(human_grasp("pinch", 0.4).flexion, pinch_pose(0.4).flexion)
    with pytest.raises(ValueError, match="unknown human grasp"):
        human_grasp("fist", 0.5)


def test_pinch_shape_is_linear_in_the_closure_and_validated():
    from oat_teleop.hand_model import PinchShape, pinch_pose

    shape = PinchShape(finger_open=(0.1, 0.2, 0.3), finger_close=(0.5, 0.6, 0.7))
    mid = pinch_pose(0.5, shape=shape)
    np.testing.assert_allclose(mid.flexion[1], [0.3, 0.4, 0.5])  # halfway, index
    np.testing.assert_allclose(mid.flexion[2], [0.3, 0.4, 0.5])  # middle = index
    np.testing.assert_allclose(mid.flexion[3], shape.curl)
    with pytest.raises(ValueError, match="opposition_close"):
        PinchShape(opposition_close=1.5)
