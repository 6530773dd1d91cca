"""`HandSource`: an iterator of `HandFrame | None` with a live-view image and intrinsics."""

from __future__ import annotations

import logging
from collections.abc import Iterator

from numpy.typing import NDArray

from oat_teleop.types import CameraIntrinsics, HandFrame

log = logging.getLogger(__name__)


class HandSource(Iterator[HandFrame | None]):
    """Iterator of `HandFrame | None` (None: no hand of the configured side in that frame);
    with `DetectorConfig.all_hands` the detecting sources give `list[HandFrame]` instead,
    every hand in view (empty: none).

    Attributes (valid after the first item):
        last_image: (H, W, 3) uint8 RGB image the last item came from, in the geometry the
            landmarks refer to (un-mirrored); None for sources without images (replay).
        last_t: capture time of the last item [s], also for items that are None.
        image_size: (width, height) [px], or None before it is known.
        frames_read: items produced so far.
    Subclasses implement `_next()` (raise StopIteration at the end) and optionally `_close()`.
    """

    def __init__(self, intrinsics: CameraIntrinsics | None = None) -> None:
        self.last_image: NDArray | None = None
        self.last_t: float | None = None
        self.image_size: tuple[int, int] | None = None
        self.frames_read = 0
        self._intrinsics = intrinsics
        self._closed = False

    # subclass hooks ---------------------------------------------------------------
    def _next(self) -> HandFrame | None:
        raise NotImplementedError

    def _close(self) -> None:
        pass

    # public API ---------------------------------------------------------------------
    @property
    def intrinsics(self) -> CameraIntrinsics | None:
        """The given intrinsics, else the paper's default guess for `image_size` (logged once)."""
        if self._intrinsics is None and self.image_size is not None:
            self._intrinsics = CameraIntrinsics.default_guess(*self.image_size)
            log.info("no intrinsics given; using the default guess %s", self._intrinsics)
        return self._intrinsics

    def __iter__(self) -> HandSource:
        return self

    def __next__(self) -> HandFrame | None:
        if self._closed:
            raise StopIteration
        try:
            item = self._next()
        except StopIteration:
            self.close()
            raise
        self.frames_read += 1
        frames = item if isinstance(item, list) else [item]  # all_hands: every hand seen
        if frames and frames[0] is not None:
            self.last_t = frames[0].t
            self.image_size = frames[0].image_size
        return item

    def close(self) -> None:
        """Release the camera/file/detector; idempotent."""
        if not self._closed:
            self._closed = True
            self._close()

    def __enter__(self) -> HandSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
