"""The operator's live view (pygame): the camera image with the detected landmarks and the hand
reprojected from the estimated wrist pose (the paper's Fig. 4), beside the simulation camera
with the wrist cameras inset along its bottom edge (where the fingers and the object are seen
together: what an operator lines a grasp up on), and a status line. It is also where the
keyboard is read.

With no display it is not created; the collect loop shows a progress bar instead.
"""

from __future__ import annotations

import os
from collections import Counter, deque
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from oat_teleop.types import CameraIntrinsics, HandFrame, WristPose

# MediaPipe's hand skeleton, for drawing.
BONES = (
    (0, 1), (1, 2), (2, 3), (3, 4),
    (0, 5), (5, 6), (6, 7), (7, 8),
    (5, 9), (9, 10), (10, 11), (11, 12),
    (9, 13), (13, 14), (14, 15), (15, 16),
    (13, 17), (0, 17), (17, 18), (18, 19), (19, 20),
)  # fmt: skip
DETECTED = (40, 220, 90)  # green: the detector's 2D landmarks
REPROJECTED = (60, 120, 255)  # blue: 3D landmarks placed at the estimated wrist, projected
MAX_QUEUED_PRESSES = 1024  # key presses kept for their reader [-]
INSET_SHARE = 0.36  # a wrist-camera inset's width, as a share of the simulation panel's [-]
INSET_SHARE_MANY = 0.30  # each inset's width when there are several (two arms) [-]


def display_available() -> bool:
    """True when a window can be opened (an X11/Wayland display, or SDL's offscreen driver)."""
    return bool(
        os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
        or os.environ.get("SDL_VIDEODRIVER") in ("dummy", "offscreen")
    )


def reprojection(frame: HandFrame, wrist: WristPose, intrinsics: CameraIntrinsics) -> NDArray:
    """(21, 2) pixels of the 3D landmarks placed at the estimated wrist position."""
    return intrinsics.project(frame.landmarks_3d + wrist.position)


class LiveView:
    """A pygame window: [operator image | simulation image] over a status line."""

    def __init__(self, title: str = "OAT teleop", panel_height: int = 360) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame

        # A software framebuffer: an SDL OpenGL/EGL context in this thread would fight MuJoCo's
        # offscreen EGL context (EGL_BAD_ACCESS on eglMakeCurrent).
        os.environ.setdefault("SDL_FRAMEBUFFER_ACCELERATION", "0")
        os.environ.setdefault("SDL_RENDER_DRIVER", "software")
        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
        pygame.display.init()
        pygame.font.init()
        self.pg = pygame
        self.panel_h = panel_height
        self.size = (2 * int(panel_height * 4 / 3), panel_height + 48)
        self.screen = pygame.display.set_mode(self.size)
        pygame.display.set_caption(title)
        self.font = pygame.font.Font(None, 22)
        self.has_window = True
        self.quit_requested = False
        # Every key press, in order, until a reader takes it: a key pressed while the loop is
        # inside env.step (or drawing) is queued by SDL and lands here on the next pump. Each
        # reader takes only the keys it handles, so one reader never drops another's keys; the
        # bound only drops keys nobody reads (e.g. motion keys under --interface oat).
        self._presses: deque[str] = deque(maxlen=MAX_QUEUED_PRESSES)
        self._last_sim: NDArray | None = None
        self._last_insets: list[tuple[str, NDArray]] = []

    # -------------------------------------------------------------- keyboard
    def _pump(self) -> None:
        for ev in self.pg.event.get():
            if ev.type == self.pg.QUIT:
                self.quit_requested = True
            elif ev.type == self.pg.KEYDOWN:
                self._presses.append(self.pg.key.name(ev.key))

    def held_keys(self, names: Iterable[str]) -> set[str]:
        """Those of `names` held down right now."""
        self._pump()
        pressed = self.pg.key.get_pressed()
        return {k for k in names if pressed[self.pg.key.key_code(k)]}

    def take_key_presses(self, only: Iterable[str] | None = None) -> list[str]:
        """Key presses since they were last taken (all, or just those named in `only`), in
        order; the others stay queued for their reader."""
        self._pump()
        only = None if only is None else set(only)
        out = [k for k in self._presses if only is None or k in only]
        kept = [k for k in self._presses if only is not None and k not in only]
        self._presses.clear()
        self._presses.extend(kept)
        return out

    def count_key_presses(self, only: Iterable[str]) -> Counter[str]:
        """`take_key_presses(only)` as a count per key."""
        return Counter(self.take_key_presses(only))

    # -------------------------------------------------------------- drawing
    def _blit_image(self, image: NDArray, x0: int) -> float:
        """Draw an HWC uint8 RGB image scaled into a panel; returns the scale used."""
        h, w = image.shape[:2]
        pw = self.size[0] // 2
        scale = min(pw / w, self.panel_h / h)
        self._blit_scaled(image, scale, (x0, 0))
        return scale

    def _blit_scaled(self, image: NDArray, scale: float, at: tuple[int, int]) -> None:
        h, w = image.shape[:2]
        surf = self.pg.surfarray.make_surface(np.ascontiguousarray(image.swapaxes(0, 1)))
        surf = self.pg.transform.smoothscale(surf, (int(w * scale), int(h * scale)))
        self.screen.blit(surf, at)

    def inset_rects(self, shapes: Sequence[tuple[int, int]]) -> list[tuple[int, int, int, int]]:
        """(x, y, width, height) [px] of the wrist-camera insets for images of these (H, W),
        along the simulation panel's bottom edge: one in the bottom-right corner, INSET_SHARE of
        the panel wide; several, each INSET_SHARE_MANY wide, in order from the bottom-left
        corner to the bottom-right (the front camera faces the arms, so arm0, on the arms'
        right, is on the image's left), keeping the table's middle, where the objects are,
        in view."""
        pw, n = self.size[0] // 2, len(shapes)
        width = INSET_SHARE * pw if n <= 1 else min(INSET_SHARE_MANY * pw, (pw - 4 * (n + 1)) / n)
        left, right = pw + 4, self.size[0] - 4
        rects = []
        for k, (h, w) in enumerate(shapes):
            iw, ih = int(width), int(h * width / w)
            x = right - iw if n == 1 else round(left + k * (right - left - iw) / (n - 1))
            rects.append((x, self.panel_h - 4 - ih, iw, ih))
        return rects

    def _draw_hand(self, pts: NDArray, scale: float, color: tuple[int, int, int], r: int) -> None:
        p = [(float(u) * scale, float(v) * scale) for u, v in pts]
        for a, b in BONES:
            self.pg.draw.line(self.screen, color, p[a], p[b], 2)
        for q in p:
            self.pg.draw.circle(self.screen, color, q, r)

    def update(
        self,
        operator_image: NDArray | None,
        frame: HandFrame | None,
        wrist: WristPose | None,
        intrinsics: CameraIntrinsics | None,
        sim_image: NDArray | None,
        status: str,
        hands: Sequence[tuple[HandFrame | None, WristPose | None]] = (),
        insets: Sequence[tuple[str, NDArray]] = (),
    ) -> None:
        """Draw the operator's image with the detected hand (`frame`) and its reprojection
        from the wrist estimate; `hands` are further (frame, wrist) pairs (two hands);
        `insets` are (name, image) of the wrist cameras, drawn over the simulation image. A
        call without a simulation image (or insets) shows the last ones again (the loop may
        render only every other step)."""
        self._pump()
        self.screen.fill((24, 24, 28))
        pairs = [(f, w) for f, w in ((frame, wrist), *hands) if f is not None]
        if operator_image is None and pairs:
            w, h = pairs[0][0].image_size
            operator_image = np.full((h, w, 3), 60, np.uint8)  # a virtual camera: no pixels
        if operator_image is not None:
            if operator_image.ndim == 2:
                operator_image = np.repeat(operator_image[..., None], 3, axis=2)
            scale = self._blit_image(operator_image, 0)
            for f, w in pairs:
                self._draw_hand(f.landmarks_2d, scale, DETECTED, 4)
                if w is not None and w.valid and intrinsics is not None:
                    self._draw_hand(reprojection(f, w, intrinsics), scale, REPROJECTED, 3)
        sim_image = self._last_sim if sim_image is None else sim_image
        insets = self._last_insets if not insets else list(insets)
        self._last_sim, self._last_insets = sim_image, insets
        if sim_image is not None:
            self._blit_image(sim_image, self.size[0] // 2)
        if insets:
            rects = self.inset_rects([im.shape[:2] for _, im in insets])
            for (name, im), (x, y, w, h) in zip(insets, rects, strict=True):
                self.pg.draw.rect(self.screen, (230, 230, 230), (x - 2, y - 2, w + 4, h + 4), 2)
                self._blit_scaled(im, w / im.shape[1], (x, y))
                self.screen.blit(self.font.render(name, True, (255, 255, 255)), (x + 3, y + 2))
        legend = self.font.render(
            "green: detected landmarks   blue: reprojected from the wrist estimate",
            True,
            (200, 200, 200),
        )
        self.screen.blit(legend, (8, self.panel_h + 4))
        self.screen.blit(self.font.render(status, True, (255, 255, 255)), (8, self.panel_h + 26))
        self.pg.display.flip()

    def screenshot(self, path: str) -> None:
        self.pg.image.save(self.screen, path)

    def close(self) -> None:
        self.pg.display.quit()
