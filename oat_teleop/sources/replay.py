"""Recording and replay of landmark streams (`replay:PATH`).

File format: JSON Lines, UTF-8, one JSON object per line, written and flushed line by line so
that a crash keeps every line written before it.

Line 1, the header::

    {"format": "oat_teleop.hand_stream", "version": 1, "source": "video:clip.mp4",
     "image_size": [1280, 720] | null, "intrinsics": {"fx": .., "fy": .., "cx": .., "cy": ..,
     "width": .., "height": ..} | null, "meta": {...}}

Every further line is one item of the stream, in order::

    {"i": 0, "t": 0.0, "hand": null}                      # no hand in this frame
    {"i": 1, "t": 0.033, "hand": {"handedness": "right", "score": 0.97,
     "image_size": [1280, 720],
     "landmarks_2d": [[u, v], ...21],                     # px
     "landmarks_3d": [[x, y, z], ...21]}}                 # m, wrist-relative, camera axes

`i` counts items from 0, `t` is the capture time [s]. Floats are written with Python's
shortest round-trip repr, so a replay reproduces the recorded frames bit for bit. A reader
accepts a truncated last line (a crash mid-write) with a warning; anything else malformed is
an error naming the line.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from oat_teleop.sources.base import HandSource
from oat_teleop.types import CameraIntrinsics, HandFrame

log = logging.getLogger(__name__)

FORMAT = "oat_teleop.hand_stream"
VERSION = 1


def frame_to_dict(frame: HandFrame) -> dict[str, Any]:
    """`HandFrame` -> the JSON object of a recorded `hand` entry."""
    return {
        "handedness": frame.handedness,
        "score": float(frame.score),
        "image_size": list(frame.image_size),
        "landmarks_2d": frame.landmarks_2d.tolist(),
        "landmarks_3d": frame.landmarks_3d.tolist(),
    }


def frame_from_dict(d: dict[str, Any], t: float) -> HandFrame:
    """A recorded `hand` entry (see the module docstring) and its time [s] -> `HandFrame`."""
    return HandFrame(
        t=float(t),
        landmarks_2d=np.asarray(d["landmarks_2d"], dtype=np.float64),
        landmarks_3d=np.asarray(d["landmarks_3d"], dtype=np.float64),
        handedness=d["handedness"],
        score=float(d["score"]),
        image_size=(int(d["image_size"][0]), int(d["image_size"][1])),
    )


class Recorder:
    """Writes a stream of `HandFrame | None` to a JSON Lines file, flushing every line.

    Args:
        path: output file (its folder must exist; an existing file is overwritten).
        source: the spec it came from, stored in the header.
        intrinsics / image_size: stored in the header when known.
        meta: any extra JSON-serialisable settings for the header.
        fsync: also `os.fsync` each line (survives a power cut, not just a crash; slower).
    Use as a context manager, or `write()` then `close()`.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        source: str = "",
        intrinsics: CameraIntrinsics | None = None,
        image_size: tuple[int, int] | None = None,
        meta: dict[str, Any] | None = None,
        fsync: bool = False,
    ) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise ValueError(f"cannot record to {self.path}: folder {self.path.parent} is missing")
        self._f: IO[str] | None = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
        self._fsync = fsync
        self.count = 0
        self._line(
            {
                "format": FORMAT,
                "version": VERSION,
                "source": source,
                "image_size": list(image_size) if image_size else None,
                "intrinsics": intrinsics.to_dict() if intrinsics else None,
                "meta": meta or {},
            }
        )

    def _line(self, obj: dict[str, Any]) -> None:
        if self._f is None:
            raise RuntimeError(f"recorder for {self.path} is closed")
        self._f.write(json.dumps(obj, allow_nan=False, separators=(",", ":")) + "\n")
        self._f.flush()
        if self._fsync:
            os.fsync(self._f.fileno())

    def write(self, frame: HandFrame | None, t: float | None = None) -> None:
        """Append one item; `t` [s] is required when `frame` is None (else frame.t is used)."""
        if frame is None and t is None:
            raise ValueError("a frame without a hand needs its time t [s]")
        tt = float(frame.t if frame is not None and t is None else t)
        self._line({"i": self.count, "t": tt, "hand": frame_to_dict(frame) if frame else None})
        self.count += 1

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def record(
    stream: Iterable[HandFrame | None], path: str | os.PathLike, **kwargs: Any
) -> Iterator[HandFrame | None]:
    """Pass `stream` through unchanged while recording it to `path` (see `Recorder`).

    Items that are None take their time from the stream's `last_t` (a `HandSource`) or, failing
    that, the time they arrive. The file is closed when the stream ends, on an error and when
    the generator is closed, so whatever was recorded is kept.
    """
    if isinstance(stream, HandSource):
        kwargs.setdefault("image_size", stream.image_size)
        kwargs.setdefault("intrinsics", stream._intrinsics)
    with Recorder(path, **kwargs) as rec:
        for item in stream:
            t = getattr(stream, "last_t", None) if item is None else None
            rec.write(item, time.monotonic() if item is None and t is None else t)
            yield item


def read_header(path: str | os.PathLike) -> dict[str, Any]:
    """The header object of a recorded stream; ValueError if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"replay file {path} does not exist")
    with open(path, encoding="utf-8") as f:
        first = f.readline()
    try:
        header = json.loads(first)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not a recorded hand stream (line 1 is not JSON: {e})") from e
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ValueError(f"{path} is not a recorded hand stream (no format={FORMAT!r} header)")
    if header.get("version") != VERSION:
        raise ValueError(
            f"{path} has stream version {header.get('version')}; this reader knows {VERSION}"
        )
    return header


class ReplaySource(HandSource):
    """`replay:PATH`: the items of a recorded stream, in order (see the module docstring).

    Args:
        path: the JSON Lines file.
        realtime: sleep so that items come out at their recorded pace.
        intrinsics: override the recorded intrinsics.
    `last_image` stays None (no images are recorded).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        realtime: bool = False,
        intrinsics: CameraIntrinsics | None = None,
    ) -> None:
        self.header = read_header(path)
        if intrinsics is None and self.header.get("intrinsics"):
            intrinsics = CameraIntrinsics.from_dict(self.header["intrinsics"])
        super().__init__(intrinsics)
        self.path = Path(path)
        size = self.header.get("image_size")
        self.image_size = (int(size[0]), int(size[1])) if size else None
        self._f: IO[str] | None = open(self.path, encoding="utf-8")  # noqa: SIM115
        self._f.readline()
        self._lineno = 1
        self._realtime = realtime
        self._t0: tuple[float, float] | None = None  # (recorded t, wall clock) of item 0

    def _next(self) -> HandFrame | None:
        if self._f is None:
            raise StopIteration
        line = self._f.readline()
        self._lineno += 1
        if not line:
            raise StopIteration
        try:
            obj = json.loads(line)
            t = float(obj["t"])
            hand = obj["hand"]
            frame = frame_from_dict(hand, t) if hand is not None else None
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            if not line.endswith("\n") and not self._f.read(1):
                log.warning("%s: truncated last line %d ignored", self.path, self._lineno)
                raise StopIteration from None
            raise ValueError(f"{self.path} line {self._lineno} is malformed: {e}") from e
        if self._realtime:
            now = time.monotonic()
            if self._t0 is None:
                self._t0 = (t, now)
            else:
                delay = (t - self._t0[0]) - (now - self._t0[1])
                if delay > 0:
                    time.sleep(delay)
        self.last_t = t
        return frame

    def _close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
