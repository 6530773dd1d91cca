"""The issue-13 options of `collect`: --hand, --mirrored, --wrist-refit, --hand-length."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_hand_option_reaches_the_operator_and_the_detector():
    """`collect --hand left`: the synthetic operator shows a left hand, and a detector source
    is configured for the left hand (the pipeline mirrors it onto the right robot hand)."""
    from collect.cli import build_parser
    from collect.session import make_env, make_oat_interface

    args = build_parser().parse_args(["--hand", "left", "--mirrored"])
    assert (args.hand, args.mirrored) == ("left", True)
    env = make_env("stack", "ur5e_2f85", ("front",), None, obs_type="state")
    iface = make_oat_interface(env, "synthetic", hand=args.hand)
    obs, _ = env.reset(seed=0)
    iface.reset(env, obs, seed=0)
    frames = [iface.act(obs).frame for _ in range(5)]
    env.close()
    assert {f.handedness for f in frames if f is not None} == {"left"}


def test_wrist_refit_and_hand_length_reach_the_estimator():
    from collect.cli import build_parser
    from collect.session import _wrist_options, make_env, make_oat_interface

    args = build_parser().parse_args(["--wrist-refit", "--hand-length", "0.2057"])
    env = make_env("stack", "ur5e_2f85", ("front",), None, obs_type="state")
    iface = make_oat_interface(env, "synthetic", wrist=_wrist_options(args))
    env.close()
    est = iface.pipeline.estimator
    assert est.refit is not None
    assert abs(est.refit.settings()["hand_length_m"] - 0.2057) < 1e-9


def test_a_hand_length_in_centimetres_is_refused_with_a_clear_message(tmp_path):
    cmd = [sys.executable, "-m", "collect", "--view", "none", "--quiet", "--source", "synthetic"]
    cmd += ["--root", str(tmp_path / "ds"), "--hand-length", "19"]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "--hand-length is in metres" in r.stderr and "Traceback" not in r.stderr


def test_a_left_hand_drives_the_robot_as_the_mirror_image_of_a_right_hand():
    """The documented mirror: a left hand that moves as the mirror image (camera x -> -x) of
    a right hand gives the same gripper command, and the robot's motion is the right hand's
    with the camera-x component mirrored (the wrist moves where the hand moves; the palm frame
    is the mirrored one, so the fingers map thumb to thumb)."""
    import numpy as np

    from oat_teleop.hand_model import HandModel, grasp_pose, hand_frame_from_keypoints
    from oat_teleop.mapping import base_R_camera_for
    from oat_teleop.pipeline import build_pipeline
    from oat_teleop.types import CameraIntrinsics, HandFrame

    sys.path.insert(0, str(REPO / "tests" / "oat_teleop"))
    from toy_hands import toy_gripper  # the test suite's toy robot hand

    cam = CameraIntrinsics(500.0, 500.0, 320.0, 240.0, 640, 480)
    facing = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    mirror = np.diag([-1.0, 1.0, 1.0])
    ee = (np.array([0.4, 0.0, 0.3]), np.eye(3))

    def run(left: bool):
        pipe = build_pipeline(
            cam, toy_gripper(), "ur5e_2f85", placement="front", filter_config=None, beta2=0.0
        )
        pipe.engage()
        out = []
        for k in range(30):
            pos = np.array([0.03 * np.sin(k / 5), 0.01 * k / 30, 0.5 - 0.002 * k])
            kp = HandModel("right").keypoints(grasp_pose(k / 30), facing, pos)
            f = hand_frame_from_keypoints(kp, cam, "right", t=k / 30)
            if left:  # the mirror image of the scene: a left hand
                l2 = f.landmarks_2d * [-1.0, 1.0] + [2 * cam.cx, 0.0]
                f = HandFrame(f.t, l2, f.landmarks_3d @ mirror, "left", 1.0, f.image_size)
            out.append(pipe.step(f, ee))
        return out

    right, left = run(False), run(True)
    b_r_c = base_R_camera_for("front")
    for r, lft in zip(right[6:], left[6:], strict=True):
        np.testing.assert_allclose(lft.hand, r.hand, atol=1e-6)
        d_right = b_r_c.T @ (r.wrist_position - ee[0])  # camera-frame robot displacement
        d_left = b_r_c.T @ (lft.wrist_position - ee[0])
        np.testing.assert_allclose(d_left, mirror @ d_right, atol=1e-6)
    assert max(abs(x.hand[0] - right[6].hand[0]) for x in right[6:]) > 0.05  # it did grasp


def test_the_live_view_status_names_the_keys_of_the_interface_in_use():
    """The status line under the keyboard names every key the device reacts to and no clutch
    (which only OAT has); under OAT it names the clutch."""
    from types import SimpleNamespace

    import numpy as np

    from collect import cli, devices
    from collect.interfaces import Step

    shown = []
    view = SimpleNamespace(update=lambda *a, **k: shown.append(a[-1]))
    args = SimpleNamespace(episodes=3, fps=30)
    step = Step(action=np.zeros(10), engaged=True)
    keyboard = SimpleNamespace(device=devices.KeyboardDevice(SimpleNamespace(has_window=True)))
    cli._update_view(view, keyboard, step, {}, args, 0, 30, False, [1 / 30])
    words = shown[-1].split("|")[-1].replace("/", " ").split()
    assert set(devices.MOTION_KEYS) | {devices.GRIPPER_KEY} <= set(words)
    assert "clutch" not in shown[-1] and "ENGAGED" not in shown[-1]
    oat = SimpleNamespace(toggle_clutch=lambda: None)
    cli._update_view(view, oat, step, {}, args, 0, 30, False, [1 / 30])
    assert "ENGAGED" in shown[-1] and "space clutch" in shown[-1]
    assert np.isfinite(float(shown[-1].split(" Hz")[0].split()[-1]))
    assert "arm clutch" not in shown[-1]  # one arm: no per-arm keys
    from collect.interfaces import HandSignal

    two = SimpleNamespace(toggle_clutch=lambda: None, toggle_arm_clutch=lambda arm: None)
    hands = (HandSignal(None, None, False), HandSignal(None, None, True))
    cli._update_view(
        view, two, Step(np.zeros(20), False, hands=hands), {}, args, 0, 30, False, [1 / 30]
    )
    assert "arm0 off arm1 on" in shown[-1] and "1/2 arm clutch" in shown[-1]
