"""`PrefetchSource`: run a hand source (camera/file + MediaPipe) in its own thread.

    thread:  source.__next__ (read frame, MediaPipe) ─▶ bounded queue ─▶ __next__ (the loop:
                                                                         pipeline, env, recorder)

Detection and the consumer (simulation, recording) then overlap: the loop rate is set by the
slower of the two, not by their sum. MediaPipe and OpenCV release the GIL while they work, so
the overlap is real on two cores. Items come out in order with the image and time they were
detected from (`last_image`, `last_t` refer to the item just returned). `latest_only=True`
(for a live camera) keeps only the newest detection, so a slow consumer never works on stale
frames; otherwise (files) every item is delivered.
"""

from __future__ import annotations

import queue
import threading
from typing import Any

from oat_teleop.sources.base import HandSource

_END = object()


class PrefetchSource(HandSource):
    """Wrap `source` so that its items are produced in a background thread.

    Args:
        source: any HandSource (or iterator of HandFrame | None with `last_image`).
        depth: queue length (items detected ahead of the consumer).
        latest_only: drop all but the newest queued item (a live camera).
    """

    def __init__(self, source: Any, depth: int = 2, latest_only: bool = False) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        super().__init__(getattr(source, "_intrinsics", None))
        self.source = source
        self.latest_only = bool(latest_only)
        self.dropped = 0  # items dropped by latest_only
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._produce, name="hand-detector", daemon=True)
        self._thread.start()

    @property
    def intrinsics(self):  # the wrapped source's (its default guess needs its image size)
        return getattr(self.source, "intrinsics", None)

    def _produce(self) -> None:
        try:
            for item in self.source:
                entry = (item, getattr(self.source, "last_image", None), self.source.last_t)
                while not self._stop.is_set():
                    try:
                        self._queue.put(entry, timeout=0.1)
                        break
                    except queue.Full:
                        if self.latest_only:
                            try:
                                self._queue.get_nowait()
                                self.dropped += 1
                            except queue.Empty:
                                pass
                if self._stop.is_set():
                    return
            self._put_final((_END, None, None))
        except BaseException as e:  # noqa: BLE001 - handed to the consumer, raised there
            self._put_final((e, None, None))

    def _put_final(self, entry: tuple) -> None:
        while not self._stop.is_set():
            try:
                self._queue.put(entry, timeout=0.1)
                return
            except queue.Full:
                continue

    def _next(self):
        item, image, t = self._queue.get()
        if item is _END:
            raise StopIteration
        if isinstance(item, BaseException):
            raise item
        self.last_image = image
        self.last_t = t
        return item

    def _close(self) -> None:
        self._stop.set()
        try:  # unblock a producer waiting on a full queue
            while True:
                self._queue.get_nowait()
        except queue.Empty:
            pass
        self._thread.join(timeout=5.0)
        close = getattr(self.source, "close", None)
        if close is not None:
            close()
