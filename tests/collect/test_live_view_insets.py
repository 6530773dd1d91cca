"""The live view shows the wrist cameras beside the scene (what the operator lines a grasp up
on): a real pygame window on a private Xvfb display, read back pixel by pixel, and the collect
loop's view hook handing it every wrist camera of the observation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np


def _solid(h, w, rgb):
    return np.broadcast_to(np.array(rgb, np.uint8), (h, w, 3)).copy()


def test_wrist_cameras_are_drawn_over_the_scene_and_kept_between_renders(
    display, monkeypatch, tmp_path
):
    import pygame

    from collect.live_view import LiveView

    monkeypatch.setenv("DISPLAY", display)
    view = LiveView(title="insets")
    try:
        scene = _solid(96, 128, (200, 30, 30))
        wrists = [("arm0_wrist", _solid(96, 128, (30, 200, 30))),
                  ("arm1_wrist", _solid(96, 128, (30, 30, 200)))]  # fmt: skip
        view.update(None, None, None, None, scene, "status", insets=wrists)
        view.update(None, None, None, None, None, "next step: nothing rendered")
        path = tmp_path / "view.png"
        view.screenshot(str(path))
        img = pygame.surfarray.array3d(pygame.image.load(str(path))).swapaxes(0, 1)
        rects = view.inset_rects([(96, 128), (96, 128)])
        for (x, y, w, h), (_, im) in zip(rects, wrists, strict=True):
            core = img[y + h // 2 - 5 : y + h // 2 + 5, x + w // 2 - 5 : x + w // 2 + 5]
            np.testing.assert_array_equal(core.reshape(-1, 3), im[:100].reshape(-1, 3)[:100])
        # the scene itself, away from the insets (the panel's top right), kept from the last
        # render although the second update had none
        pw = view.size[0] // 2
        np.testing.assert_array_equal(img[10, pw + pw // 2], (200, 30, 30))
        # in order left to right inside the scene panel (arm0 is on the front view's left),
        # apart, and leaving the bottom edge's middle (where the objects are) free
        (x0, _, w0, _), (x1, _, w1, _) = rects
        assert pw <= x0 < x0 + w0 < pw + pw // 2 - 20 < pw + pw // 2 + 20 < x1 < x1 + w1 <= 2 * pw
        np.testing.assert_array_equal(img[rects[0][1] + 10, pw + pw // 2], (200, 30, 30))
    finally:
        view.close()


def test_the_collect_view_hook_passes_every_wrist_camera_of_the_observation():
    from collect import cli
    from collect.interfaces import Step

    calls = []
    view = SimpleNamespace(update=lambda *a, **k: calls.append((a, k)))
    args = SimpleNamespace(episodes=1, fps=30)
    pixels = {
        n: _solid(4, 4, (k, 0, 0)) for k, n in enumerate(("front", "arm0_wrist", "arm1_wrist"))
    }
    obs = {"pixels": pixels}
    cli._update_view(
        view, SimpleNamespace(), Step(np.zeros(20), False), obs, args, 0, 3, False, [0.03]
    )
    a, k = calls[-1]
    assert a[4] is pixels["front"]
    assert [n for n, _ in k["insets"]] == ["arm0_wrist", "arm1_wrist"]
    assert all(im is pixels[n] for n, im in k["insets"])
