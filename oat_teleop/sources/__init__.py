"""Hand sources: everything that produces `HandFrame | None` streams, by kind (`SOURCE_KINDS`).

    open_source("webcam:0") | "video:PATH" | "images:DIR" | "replay:PATH" | "synthetic:<task>"
        -> HandSource (an iterator of HandFrame | None; .last_image, .image_size, .intrinsics,
           .close(), a context manager)

`record(source, path)` passes any stream through while writing it to the replay format
(`replay.py`). The MediaPipe model is found or built by `model.resolve_model` (set-up step:
``uv run python -m oat_teleop.sources.model --build``). See README.md in this folder.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from oat_teleop.sources.base import HandSource
from oat_teleop.sources.camera import VideoSource, WebcamSource
from oat_teleop.sources.detector import DetectorConfig, HandDetector, as_rgb
from oat_teleop.sources.images import ImageFolderSource
from oat_teleop.sources.iterator import IteratorSource
from oat_teleop.sources.prefetch import PrefetchSource
from oat_teleop.sources.replay import Recorder, ReplaySource, read_header, record
from oat_teleop.types import CameraIntrinsics, HandFrame

__all__ = [
    "DetectorConfig",
    "HandDetector",
    "HandSource",
    "ImageFolderSource",
    "IteratorSource",
    "ModelNotFoundError",
    "PrefetchSource",
    "Recorder",
    "ReplaySource",
    "SOURCE_KINDS",
    "SPEC_FORMS",
    "OpenRequest",
    "SourceKind",
    "VideoSource",
    "WebcamSource",
    "as_rgb",
    "open_source",
    "read_header",
    "record",
    "resolve_model",
    "source_kind",
]


def __getattr__(name: str) -> Any:
    # model.py is imported on first use, so `python -m oat_teleop.sources.model` runs cleanly
    if name in ("ModelNotFoundError", "resolve_model"):
        from oat_teleop.sources import model

        return getattr(model, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_DETECTOR_KEYS = {f for f in DetectorConfig.__dataclass_fields__}


@dataclass(frozen=True)
class OpenRequest:
    """What `open_source` was given, for a `SourceKind.open` (see `open_source` for each)."""

    spec: str
    arg: str
    intrinsics: CameraIntrinsics | None
    detector_config: DetectorConfig | None
    detector_options: dict[str, Any]
    operator: Iterable[HandFrame | None] | None
    width: int | None
    height: int | None
    fps: float | None
    stride: int
    max_frames: int | None
    realtime: bool

    def detector(self) -> DetectorConfig:
        """The detector config (built from the keywords only for sources that detect)."""
        if self.detector_config is not None:
            return self.detector_config
        return DetectorConfig(**self.detector_options)


@dataclass(frozen=True)
class SourceKind:
    """One kind of hand source: its spec form, how it opens and what it declares.

    Attributes:
        form: the spec form, e.g. "video:PATH" (its prefix before ":" is the kind's name).
        open: OpenRequest -> HandSource; raises ValueError / RuntimeError with a clear message.
        operated_by_person: a person moves their hand in front of a live camera: they engage
            the clutch themselves and the loop runs at the camera's pace.
        closed_loop: the source must be told each step what the robot is meant to do (the
            synthetic operator): whoever runs the env feeds it (`collect`).
        own_intrinsics: the stream carries the intrinsics it was recorded with (a replay), so
            a missing --intrinsics is no guess.
        needs_arg: the form has a mandatory argument after ":".
    """

    form: str
    open: Callable[[OpenRequest], HandSource]
    operated_by_person: bool = False
    closed_loop: bool = False
    own_intrinsics: bool = False
    needs_arg: bool = True

    @property
    def name(self) -> str:
        return self.form.partition(":")[0].partition("[")[0]


def _open_webcam(r: OpenRequest) -> HandSource:
    try:
        index = int(r.arg) if r.arg else 0
    except ValueError:
        raise ValueError(f"webcam index must be an integer, got {r.arg!r} in {r.spec!r}") from None
    return WebcamSource(
        index, r.width, r.height, r.fps, detector=r.detector(), intrinsics=r.intrinsics
    )


def _open_synthetic(r: OpenRequest) -> HandSource:
    if r.operator is None:
        raise ValueError(
            f"{r.spec!r} needs its operator: build the synthetic operator for task {r.arg!r} "
            "where the env and its scripted expert are known (the collect loop) and pass it "
            "as open_source(spec, operator=<iterable of HandFrame | None>)"
        )
    return IteratorSource(r.operator, intrinsics=r.intrinsics, name=r.spec)


SOURCE_KINDS: dict[str, SourceKind] = {
    k.name: k
    for k in (
        SourceKind("webcam[:N]", _open_webcam, operated_by_person=True, needs_arg=False),
        SourceKind(
            "video:PATH",
            lambda r: VideoSource(
                r.arg, r.detector(), r.intrinsics, stride=r.stride, max_frames=r.max_frames
            ),
        ),
        SourceKind(
            "images:DIR",
            lambda r: ImageFolderSource(r.arg, r.detector(), r.intrinsics, fps=r.fps or 30.0),
        ),
        SourceKind(
            "replay:PATH",
            lambda r: ReplaySource(r.arg, realtime=r.realtime, intrinsics=r.intrinsics),
            own_intrinsics=True,
        ),
        SourceKind("synthetic:<task>", _open_synthetic, closed_loop=True),
    )
}
"""The hand sources by kind (the spec's prefix); a new source is one entry here."""

SPEC_FORMS = tuple(k.form for k in SOURCE_KINDS.values())


def source_kind(spec: str) -> SourceKind:
    """The `SourceKind` of a spec ("webcam:1" -> webcam); ValueError listing the forms."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"source spec must be a non-empty string, one of {SPEC_FORMS}")
    name, _, arg = spec.partition(":")
    kind = SOURCE_KINDS.get(name)
    if kind is None or (kind.needs_arg and not arg):
        raise ValueError(f"unknown hand source spec {spec!r}; use one of {SPEC_FORMS}")
    return kind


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
    """Open a hand source from a spec string (`SPEC_FORMS`, the kinds of `SOURCE_KINDS`).

    Args:
        spec: "webcam" / "webcam:N", "video:PATH", "images:DIR", "replay:PATH", "synthetic:<task>".
        intrinsics: camera intrinsics if known (else each source's default guess / recording).
        detector: a `DetectorConfig`; or pass its fields as keywords (`hand="left"`,
            `mirrored=True`, `mode="live_stream"`, `model_path=...`, `detect_width=640`).
        operator: for `synthetic:<task>`, the operator object: an iterable of HandFrame | None
            built by the caller, which knows the env and its scripted expert. It may expose
            `intrinsics`, `image_size`, `last_image`, `close()`.
        width, height, fps: requested webcam resolution [px] and rate [Hz]; fps is also the
            time base of `images:`.
        stride, max_frames: for `video:` (every stride-th frame, at most max_frames items).
        realtime: for `replay:`, emit items at their recorded pace.
    Raises:
        ValueError: an unknown spec, a missing/corrupt file or folder, bad options.
        RuntimeError: a camera that does not open; a MediaPipe model that cannot be found.
    """
    kind = source_kind(spec)
    unknown = set(detector_options) - _DETECTOR_KEYS
    if unknown:
        raise ValueError(
            f"unknown option(s) {sorted(unknown)} for open_source; detector options are "
            f"{sorted(_DETECTOR_KEYS)}"
        )
    if detector is not None and detector_options:
        raise ValueError("pass either detector=DetectorConfig(...) or detector keywords, not both")
    request = OpenRequest(
        spec=spec,
        arg=spec.partition(":")[2],
        intrinsics=intrinsics,
        detector_config=detector,
        detector_options=dict(detector_options),
        operator=operator,
        width=width,
        height=height,
        fps=fps,
        stride=stride,
        max_frames=max_frames,
        realtime=realtime,
    )
    return kind.open(request)
