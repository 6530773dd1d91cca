"""`IteratorSource`: any iterable of `HandFrame | None` as a `HandSource` (the synthetic hook)."""

from __future__ import annotations

from collections.abc import Iterable

from numpy.typing import NDArray

from oat_teleop.sources.base import HandSource
from oat_teleop.types import CameraIntrinsics, HandFrame


class IteratorSource(HandSource):
    """Wraps an iterable of `HandFrame | None`, e.g. the synthetic operator.

    If the wrapped object has `intrinsics`, `image_size`, `last_image` or `last_t` (or `t`)
    attributes they are passed through (read after each item); its `close()` is called on close. The
    wrapped object itself is `operator` (the caller feeds a closed-loop operator through it).
    """

    def __init__(
        self,
        items: Iterable[HandFrame | None],
        intrinsics: CameraIntrinsics | None = None,
        name: str = "iterator",
    ) -> None:
        if not hasattr(items, "__iter__"):
            raise ValueError(f"{name}: expected an iterable of HandFrame | None, got {items!r}")
        if intrinsics is None:
            intrinsics = getattr(items, "intrinsics", None)
        super().__init__(intrinsics)
        self.name = name
        self._obj = items
        self.operator = items
        self._it = iter(items)
        self.image_size = getattr(items, "image_size", None)

    def _next(self) -> HandFrame | None:
        item = next(self._it)
        if item is not None and not isinstance(item, HandFrame):
            kind = type(item).__name__
            raise ValueError(f"{self.name} yielded {kind}; expected HandFrame | None")
        img: NDArray | None = getattr(self._obj, "last_image", None)
        self.last_image = img
        if item is not None:
            self.last_t = item.t
        else:  # the wrapped clock (the synthetic operator's `t`) when the frame was dropped
            self.last_t = getattr(self._obj, "last_t", getattr(self._obj, "t", self.last_t))
        size = getattr(self._obj, "image_size", None)
        if size is not None:
            self.image_size = tuple(size)  # type: ignore[assignment]
        return item

    def _close(self) -> None:
        close = getattr(self._obj, "close", None)
        if callable(close):
            close()
