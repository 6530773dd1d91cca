"""Hand sources: everything that produces `HandFrame | None` streams (DESIGN.md, issue 4).

    open_source("webcam:0") | "video:PATH" | "images:DIR" | "replay:PATH" | "synthetic:<task>"
        -> HandSource (an iterator of HandFrame | None; .last_image, .image_size, .intrinsics,
           .close(), a context manager)

`record(source, path)` passes any stream through while writing it to the replay format
(`replay.py`). The MediaPipe model is found or built by `model.resolve_model` (set-up step:
``uv run python -m oat_teleop.sources.model --build``). See README.md in this folder.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from oat_teleop.sources.base import HandSource
from oat_teleop.sources.camera import VideoSource, WebcamSource
from oat_teleop.sources.detector import DetectorConfig, HandDetector, as_rgb
from oat_teleop.sources.images import ImageFolderSource
from oat_teleop.sources.iterator import IteratorSource
from oat_teleop.sources.replay import Recorder, ReplaySource, read_header, record
from oat_teleop.types import CameraIntrinsics, HandFrame

__all__ = [
    "DetectorConfig",
    "HandDetector",
    "HandSource",
    "ImageFolderSource",
    "IteratorSource",
    "ModelNotFoundError",
    "Recorder",
    "ReplaySource",
    "SPEC_FORMS",
    "VideoSource",
    "WebcamSource",
    "as_rgb",
    "open_source",
    "read_header",
    "record",
    "resolve_model",
]


def __getattr__(name: str) -> Any:
    # model.py is imported on first use, so `python -m oat_teleop.sources.model` runs cleanly
    if name in ("ModelNotFoundError", "resolve_model"):
        from oat_teleop.sources import model

        return getattr(model, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


SPEC_FORMS = ("webcam[:N]", "video:PATH", "images:DIR", "replay:PATH", "synthetic:<task>")
_DETECTOR_KEYS = {f for f in DetectorConfig.__dataclass_fields__}


def open_source(
    spec: str,
    *,
    intrinsics: CameraIntrinsics | None = None,
    detector: DetectorConfig | None = None,
    operator: Iterable[HandFrame | None] | None = None,
    width: int | None = 1280,
    height: int | None = 720,
    fps: float | None = 30.0,
    stride: int = 1,
    max_frames: int | None = None,
    realtime: bool = False,
    **detector_options: Any,
) -> HandSource:
    """Open a hand source from a spec string (`SPEC_FORMS`).

    Args:
        spec: "webcam" / "webcam:N", "video:PATH", "images:DIR", "replay:PATH", "synthetic:<task>".
        intrinsics: camera intrinsics if known (else each source's default guess / recording).
        detector: a `DetectorConfig`; or pass its fields as keywords (`hand="left"`,
            `mirrored=True`, `mode="live_stream"`, `model_path=...`, `detect_width=640`).
        operator: for `synthetic:<task>`, the operator object: an iterable of HandFrame | None
            built by the caller, which knows the env and its scripted expert (DESIGN.md). It may
            expose `intrinsics`, `image_size`, `last_image`, `close()`.
        width, height, fps: requested webcam resolution [px] and rate [Hz]; fps is also the
            time base of `images:`.
        stride, max_frames: for `video:` (every stride-th frame, at most max_frames items).
        realtime: for `replay:`, emit items at their recorded pace.
    Raises:
        ValueError: an unknown spec, a missing/corrupt file or folder, bad options.
        RuntimeError: a camera that does not open; a MediaPipe model that cannot be found.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"source spec must be a non-empty string, one of {SPEC_FORMS}")
    unknown = set(detector_options) - _DETECTOR_KEYS
    if unknown:
        raise ValueError(
            f"unknown option(s) {sorted(unknown)} for open_source; detector options are "
            f"{sorted(_DETECTOR_KEYS)}"
        )
    if detector is not None and detector_options:
        raise ValueError("pass either detector=DetectorConfig(...) or detector keywords, not both")
    kind, _, arg = spec.partition(":")

    def cfg() -> DetectorConfig:
        return detector if detector is not None else DetectorConfig(**detector_options)

    if kind == "webcam":
        try:
            index = int(arg) if arg else 0
        except ValueError:
            raise ValueError(f"webcam index must be an integer, got {arg!r} in {spec!r}") from None
        return WebcamSource(index, width, height, fps, detector=cfg(), intrinsics=intrinsics)
    if kind == "video" and arg:
        return VideoSource(arg, cfg(), intrinsics, stride=stride, max_frames=max_frames)
    if kind == "images" and arg:
        return ImageFolderSource(arg, cfg(), intrinsics, fps=fps or 30.0)
    if kind == "replay" and arg:
        return ReplaySource(arg, realtime=realtime, intrinsics=intrinsics)
    if kind == "synthetic" and arg:
        if operator is None:
            raise ValueError(
                f"{spec!r} needs its operator: build the synthetic operator for task {arg!r} "
                "where the env and its scripted expert are known (the collect loop) and pass it "
                "as open_source(spec, operator=<iterable of HandFrame | None>)"
            )
        return IteratorSource(operator, intrinsics=intrinsics, name=spec)
    raise ValueError(f"unknown hand source spec {spec!r}; use one of {SPEC_FORMS}")
