"""The manual clutch of `OATInterface`, through the real episode loop, env, OAT pipeline and a
real replay source of a scripted hand whose wrist motion is known (`hand_script.py`).

The operator is a person (`operated_by_person=True`: the clutch is theirs; `toggle_clutch` is
what `space` in the live view calls). The expected robot motion comes from the geometry alone:
a hand displacement d (camera frame) moves the robot target by scale * base_R_camera d, and
re-engaging anchors on where the robot is, so the hand's offset during the open clutch is not
carried over.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hand_script import HOME, path_through, write_replay

from collect.loop import run_episode
from collect.session import make_oat_interface

SCALE = 2.5
# base_R_camera of the camera below the hand (the default placement), from its description:
# looking up (camera z = base +z), the image's top forward (camera -y = base +x), so camera
# x = y cross z = base +y. Columns: camera x, y, z in the base frame.
B = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
D1 = np.array([0.02, 0.0, 0.0])  # engaged: hand to the image right
D_OPEN = np.array([-0.04, 0.03, -0.03])  # clutch open: hand elsewhere
D2 = np.array([0.0, -0.02, 0.01])  # re-engaged
OFF, ON = 100, 170  # steps (1-based) after which the clutch is toggled


def test_open_clutch_holds_the_robot_and_reengaging_continues_without_a_jump(tmp_path: Path):
    from collect.session import make_env

    p1 = HOME + D1
    p2 = p1 + D_OPEN
    # (position, move frames, hold frames): still, engaged move, open-clutch move, re-engaged
    plan = [(HOME, 1, 39), (p1, 20, 40), (p2, 30, 40), (p2, 1, 19), (p2 + D2, 20, 60)]
    wrists = path_through(plan)
    replay = write_replay(tmp_path / "hand.jsonl", wrists)
    env = make_env("pick-place", "ur5e_2f85", ("front",), None, obs_type="state")
    try:
        iface = make_oat_interface(env, f"replay:{replay}", scale=SCALE, operated_by_person=True)
        assert not iface.auto_engage
        u = env.unwrapped
        targets, engaged, ee = [], [], []

        def hook(v) -> None:
            pos = u.layout.unpack(v.step.action)[0]
            targets.append(np.asarray(pos, float).copy())
            engaged.append(v.step.engaged)
            ee.append(u.ee_pose()[0])  # where the robot is after this step (MuJoCo)
            if v.steps in (1, OFF, ON):
                iface.toggle_clutch()  # what `space` does

        out = run_episode(env, iface, seed=0, hold_steps=10**6, on_step=hook)
        iface.close()
    finally:
        env.close()
    assert out.reason == "source ended" and out.steps == len(wrists)
    t, e, ee = np.array(targets), np.array(engaged), np.array(ee)
    # Engaged after the warm-up, until the toggle; open until the next; engaged again.
    assert e[10:OFF].all() and not e[OFF:ON].any() and e[ON + 5 :].all()
    # Engaged: the target moved by the mapped hand displacement (hand still at both ends).
    np.testing.assert_allclose(t[OFF - 1] - t[20], SCALE * B @ D1, atol=2e-3)
    # Open: the hand moves 5.8 cm (14.6 cm mapped) and the target does not move at all.
    assert np.array_equal(t[OFF:ON], np.repeat(t[OFF - 1 : OFF], ON - OFF, axis=0))
    # Re-engaged with the hand elsewhere: no jump, the target starts where the robot is ...
    first = ON + int(np.argmax(e[ON:]))
    ee_at_anchor = ee[first - 1]
    assert np.linalg.norm(t[first] - ee_at_anchor) < 2e-3
    steps = np.linalg.norm(np.diff(t[ON - 1 : first + 20], axis=0), axis=1)
    assert steps.max() < 5e-3, steps.max()  # vs 0.146 m if the open-clutch offset carried over
    # ... and follows the hand's motion since then, not its position.
    np.testing.assert_allclose(t[-1] - ee_at_anchor, SCALE * B @ D2, atol=2e-3)
    np.testing.assert_allclose(ee[-1], t[-1], atol=5e-3)  # the arm got there (IK, physics)
