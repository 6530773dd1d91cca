"""MediaPipe HandLandmarker (Tasks API) -> `HandFrame`.

Conversion done once, here (DESIGN.md):
- `landmarks_2d`: MediaPipe's normalised image coordinates times the input image size [px].
- `landmarks_3d`: MediaPipe's *world* landmarks [m], which are centred near the middle of the
  hand, minus landmark 0, so the wrist is at the origin. Their axes are the camera's
  (x right, y down, z away from the camera), as OpenCV's.
- `handedness`: the operator's anatomical hand. Checked on the real right-hand video
  (tests/oat_teleop/sources/test_mediapipe_video.py): mediapipe 1.2.3's Tasks API labels a real
  right hand in an *un-mirrored* camera image "Right" (621-frame video: all detections "Right"),
  and "Left" when the same image is flipped horizontally. So for a normal camera the Tasks label
  is used as is; the legacy `solutions.hands` API assumed a selfie-mirrored input and reported
  the opposite label, which is why old code flips it. For a camera that delivers mirrored
  (selfie-view) images, pass `mirrored=True`: the label is swapped and the landmarks are
  un-mirrored (u -> W - u, x -> -x), so downstream always sees the geometry of a real camera.

Running modes: "video" (tracking between frames; timestamps must increase), "live_stream"
(MediaPipe's asynchronous graph, which also tracks; `detect` waits for its own result) and
"image" (each image independent, for stills).

Several hands in view: MediaPipe looks for `num_hands` (2) and the configured hand is reported.
Because MediaPipe keeps running its palm detector while it tracks fewer hands than it looks for,
stream modes track with a 1-hand graph until another hand shows up, then use the 2-hand graph
(`single_hand_tracking`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from oat_teleop.types import WRIST, HandFrame

os.environ.setdefault("GLOG_minloglevel", "2")  # silence MediaPipe's INFO chatter

log = logging.getLogger(__name__)

RunningMode = Literal["image", "video", "live_stream"]
HandChoice = Literal["left", "right", "any"]
ColorOrder = Literal["rgb", "bgr"]
_MODES = ("image", "video", "live_stream")
_HANDS = ("left", "right", "any")


@dataclass(frozen=True)
class DetectorConfig:
    """Settings of `HandDetector`, validated on construction.

    Attributes:
        model_path: explicit hand_landmarker.task; None resolves it (see `model.resolve_model`).
        model: which of the mediapipe 0.10.14 wheel's models to resolve when `model_path` is
            None: "full" (default) or "lite" (benchmarks/README.md compares them).
        mode: MediaPipe running mode ("video", "live_stream" for streams; "image" for stills).
        hand: which of the operator's hands to report when several are in view ("any": the
            most confident).
        mirrored: the input images are horizontally mirrored (selfie view); undone here.
        num_hands: hands MediaPipe looks for (2 lets us pick the configured one).
        single_hand_tracking: in the stream modes, track with a 1-hand graph while no other
            hand is reported, and switch to a `num_hands` graph when one is (back after
            `switch_back_frames` frames without one). MediaPipe runs its palm detector on every
            frame while it tracks fewer than `num_hands` hands, so this roughly halves the cost
            of the usual one-hand case. False: always the `num_hands` graph.
        switch_back_frames: frames without another hand before returning to the 1-hand graph.
        min_detection_confidence / min_presence_confidence / min_tracking_confidence: MediaPipe's
            thresholds in [0, 1].
        detect_width: resize images to this width [px] before MediaPipe (aspect kept;
            landmarks are still reported in the input image's pixels); None = native size.
        live_timeout: how long `detect` waits for a live-stream result [s].
        all_hands: the sources that detect (webcam, video, images) report every hand in view,
            a `list[HandFrame]` per image (`detect_all`; two-handed teleoperation), instead of
            the configured one; `hand` is then ignored.
    """

    model_path: str | None = None
    model: Literal["full", "lite"] = "full"
    mode: RunningMode = "video"
    hand: HandChoice = "right"
    mirrored: bool = False
    num_hands: int = 2
    single_hand_tracking: bool = True
    switch_back_frames: int = 30
    min_detection_confidence: float = 0.5
    min_presence_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    detect_width: int | None = None
    live_timeout: float = 2.0
    all_hands: bool = False

    def __post_init__(self) -> None:
        if self.model not in ("full", "lite"):
            raise ValueError(f"model must be 'full' or 'lite', got {self.model!r}")
        if self.mode not in _MODES:
            raise ValueError(f"mode must be one of {_MODES}, got {self.mode!r}")
        if self.hand not in _HANDS:
            raise ValueError(f"hand must be one of {_HANDS}, got {self.hand!r}")
        if not 1 <= self.num_hands <= 4:
            raise ValueError(f"num_hands must be in 1..4, got {self.num_hands}")
        thresholds = (
            "min_detection_confidence",
            "min_presence_confidence",
            "min_tracking_confidence",
        )
        for name in thresholds:
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        if self.detect_width is not None and self.detect_width < 32:
            raise ValueError(f"detect_width must be >= 32 px or None, got {self.detect_width}")
        if self.switch_back_frames < 1:
            raise ValueError(f"switch_back_frames must be >= 1, got {self.switch_back_frames}")
        if self.live_timeout <= 0:
            raise ValueError(f"live_timeout must be positive [s], got {self.live_timeout}")


def as_rgb(image: NDArray, color: ColorOrder = "rgb") -> NDArray:
    """Any uint8 image (H, W), (H, W, 1), (H, W, 3) or (H, W, 4) -> contiguous (H, W, 3) RGB.

    `color` says whether 3/4-channel input is RGB(A) or BGR(A) (OpenCV's order).
    """
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ValueError(
            f"images must be uint8 (0-255), got {img.dtype}; convert with "
            "(np.clip(img, 0, 1) * 255).astype(np.uint8) for floats in [0, 1]"
        )
    if color not in ("rgb", "bgr"):
        raise ValueError(f"color must be 'rgb' or 'bgr', got {color!r}")
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (3, 4)):
        raise ValueError(
            f"images must be (H, W), (H, W, 1), (H, W, 3) or (H, W, 4); got {img.shape}"
        )
    if img.shape[0] < 16 or img.shape[1] < 16:
        raise ValueError(f"image {img.shape[1]}x{img.shape[0]} is too small (need >= 16x16 px)")
    if img.ndim == 3 and img.shape[2] == 3 and color == "rgb":
        return np.ascontiguousarray(img)
    # OpenCV's conversions, not numpy's reversed-stride copy: for a 1280x720 frame
    # `np.ascontiguousarray(bgr[:, :, ::-1])` costs ~6 ms of CPU, cv2.cvtColor ~0.5 ms
    # (benchmarks/README.md, issue 13), on the detector thread that sets the loop rate.
    code = {
        2: cv2.COLOR_GRAY2RGB,
        3: cv2.COLOR_BGR2RGB,
        4: cv2.COLOR_BGRA2RGB if color == "bgr" else cv2.COLOR_RGBA2RGB,
    }[img.shape[2] if img.ndim == 3 else 2]
    return cv2.cvtColor(np.ascontiguousarray(img), code)


class HandDetector:
    """MediaPipe HandLandmarker that returns the configured hand as a `HandFrame` (or None).

    Use as a context manager or call `close()`: MediaPipe's graphs hold native resources.
    Attributes: `switches` counts changes to the `num_hands` graph; `active_hands` is the
    graph in use (1 or `num_hands`).
    """

    def __init__(self, config: DetectorConfig | None = None, **overrides: object) -> None:
        if config is None:
            config = DetectorConfig(**overrides)  # type: ignore[arg-type]
        elif overrides:
            raise ValueError("pass either a DetectorConfig or keyword overrides, not both")
        from oat_teleop.sources.model import resolve_model  # lazy: `-m ...model` stays clean

        self.config = config
        self.model_path = str(resolve_model(config.model_path, variant=config.model))
        self._cond = threading.Condition()
        self._live_results: dict[int, object] = {}
        self._graphs: dict[int, object] = {}
        self._closed = False
        self._start()
        self._graph(self.active_hands)  # load now: a bad model fails here, not mid-stream

    def _start(self) -> None:
        c = self.config
        single = c.single_hand_tracking and c.mode != "image" and c.hand != "any"
        self._adaptive = single and c.num_hands > 1
        self.active_hands = 1 if single else c.num_hands
        self.switches = 0
        self._clean_frames = 0
        self._last_ms = -1

    def _graph(self, num_hands: int):  # -> vision.HandLandmarker
        if num_hands not in self._graphs:
            self._graphs[num_hands] = self._create(num_hands)
        return self._graphs[num_hands]

    def _create(self, num_hands: int):  # -> vision.HandLandmarker
        from mediapipe.tasks.python import BaseOptions, vision

        c = self.config
        mode = {
            "image": vision.RunningMode.IMAGE,
            "video": vision.RunningMode.VIDEO,
            "live_stream": vision.RunningMode.LIVE_STREAM,
        }[c.mode]
        opts = vision.HandLandmarkerOptions(
            base_options=BaseOptions(model_asset_path=self.model_path),
            running_mode=mode,
            num_hands=num_hands,
            min_hand_detection_confidence=c.min_detection_confidence,
            min_hand_presence_confidence=c.min_presence_confidence,
            min_tracking_confidence=c.min_tracking_confidence,
            result_callback=self._on_live_result if c.mode == "live_stream" else None,
        )
        try:
            return vision.HandLandmarker.create_from_options(opts)
        except (RuntimeError, ValueError, OSError) as e:  # MediaPipe maps statuses to these
            raise RuntimeError(
                f"MediaPipe could not load the hand model {self.model_path}: {e}. Delete it "
                "and run `uv run python -m oat_teleop.sources.model --build`, or point "
                "OAT_HAND_MODEL at a valid hand_landmarker.task"
            ) from e

    # ------------------------------------------------------------------ lifecycle
    def _close_graphs(self) -> None:
        graphs, self._graphs = self._graphs, {}
        for g in graphs.values():
            g.close()

    def close(self) -> None:
        self._closed = True
        self._close_graphs()

    def __enter__(self) -> HandDetector:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown: nothing useful to report
            self.close()

    def reset(self) -> None:
        """Forget tracking state (a new stream starts; timestamps may restart)."""
        if self._closed:
            raise RuntimeError("HandDetector is closed")
        self._close_graphs()
        self._start()
        self._graph(self.active_hands)

    # ------------------------------------------------------------------ detection
    def _on_live_result(self, result: object, image: object, timestamp_ms: int) -> None:
        with self._cond:
            self._live_results[timestamp_ms] = result
            self._cond.notify_all()

    def _timestamp_ms(self, t: float) -> int:
        ms = int(round(t * 1000.0))
        if ms <= self._last_ms:  # MediaPipe needs strictly increasing timestamps
            ms = self._last_ms + 1
        self._last_ms = ms
        return ms

    def _run(self, num_hands: int, mp_image: object, ms: int, t: float) -> object | None:
        graph = self._graph(num_hands)
        mode = self.config.mode
        if mode == "image":
            return graph.detect(mp_image)
        if mode == "video":
            return graph.detect_for_video(mp_image, ms)
        graph.detect_async(mp_image, ms)
        with self._cond:
            ok = self._cond.wait_for(
                lambda: ms in self._live_results, timeout=self.config.live_timeout
            )
            result = self._live_results.pop(ms, None)
            self._live_results = {k: v for k, v in self._live_results.items() if k > ms}
        if not ok:
            log.warning("live-stream result for t=%.3f s did not arrive; frame dropped", t)
        return result

    def detect(self, image: NDArray, t: float = 0.0, color: ColorOrder = "rgb") -> HandFrame | None:
        """Detect the configured hand in one image.

        Args:
            image: uint8 (H, W[, C]) image, RGB unless `color="bgr"`; grayscale is accepted.
            t: capture time [s], monotonic (used as the MediaPipe timestamp in stream modes).
            color: channel order of 3/4-channel images.
        Returns:
            the `HandFrame` of the configured hand, or None when it is not in view.
        """
        if self._closed:
            raise RuntimeError("HandDetector is closed")
        mp_image, (w, h), ms = self._prepare(image, t, color)
        result = self._run(self.active_hands, mp_image, ms, t)
        frame, others = self._to_frame(result, t, (w, h))
        if self._adaptive:
            if others and self.active_hands == 1:
                # another hand holds the 1-hand tracker: look for the configured one as well
                self.active_hands, self.switches = self.config.num_hands, self.switches + 1
                self._clean_frames = 0
                log.info("another hand in view: tracking up to %d hands", self.active_hands)
                result = self._run(self.active_hands, mp_image, ms, t)
                frame, others = self._to_frame(result, t, (w, h))
            elif self.active_hands > 1:
                self._clean_frames = 0 if others else self._clean_frames + 1
                if self._clean_frames >= self.config.switch_back_frames:
                    self.active_hands, self._clean_frames = 1, 0
        return frame

    def _prepare(
        self, image: NDArray, t: float, color: ColorOrder
    ) -> tuple[object, tuple[int, int], int]:
        """(MediaPipe image, (width, height) of the input [px], timestamp [ms])."""
        import mediapipe as mp

        rgb = as_rgb(image, color)
        h, w = rgb.shape[:2]
        dw = self.config.detect_width
        if dw is not None and dw < w:
            dh = max(16, int(round(h * dw / w)))
            rgb = cv2.resize(rgb, (dw, dh), interpolation=cv2.INTER_AREA)
        mp_image = mp.Image(image_format=mp.ImageFormat.SRGB, data=rgb)
        ms = self._timestamp_ms(t) if self.config.mode != "image" else 0
        return mp_image, (w, h), ms

    def detect_all(
        self, image: NDArray, t: float = 0.0, color: ColorOrder = "rgb"
    ) -> list[HandFrame]:
        """Every hand in one image (up to `num_hands`, either handedness, MediaPipe's order),
        for two-handed teleoperation (`oat_teleop.hand_tracker` assigns them to arms).

        Always runs the `num_hands` graph; do not mix with `detect` on one detector."""
        if self._closed:
            raise RuntimeError("HandDetector is closed")
        mp_image, size, ms = self._prepare(image, t, color)
        return self._frames(self._run(self.config.num_hands, mp_image, ms, t), t, size)

    def read(
        self, image: NDArray, t: float = 0.0, color: ColorOrder = "rgb"
    ) -> HandFrame | None | list[HandFrame]:
        """What a source reports for one image: `detect_all` with `config.all_hands`, else
        `detect`."""
        if self.config.all_hands:
            return self.detect_all(image, t, color)
        return self.detect(image, t, color)

    def _frames(self, result: object | None, t: float, size: tuple[int, int]) -> list[HandFrame]:
        """MediaPipe result -> a `HandFrame` per valid hand (labels anatomical)."""
        w, h = size
        out: list[HandFrame] = []
        if result is None:
            return out
        for cats, lms, wlms in zip(
            result.handedness, result.hand_landmarks, result.hand_world_landmarks, strict=True
        ):
            label = cats[0].category_name.lower()  # anatomical for un-mirrored images
            if label not in ("left", "right"):
                continue
            uv = np.array([[p.x, p.y] for p in lms], dtype=np.float64)  # (21, 2) normalised
            xyz = np.array([[p.x, p.y, p.z] for p in wlms], dtype=np.float64)  # (21, 3) m
            if uv.shape != (21, 2) or xyz.shape != (21, 3):
                continue
            if not (np.all(np.isfinite(uv)) and np.all(np.isfinite(xyz))):
                continue
            if self.config.mirrored:
                label = "right" if label == "left" else "left"
                uv[:, 0] = 1.0 - uv[:, 0]
                xyz[:, 0] = -xyz[:, 0]
            out.append(
                HandFrame(
                    t=float(t),
                    landmarks_2d=uv * np.array([w, h], dtype=np.float64),
                    landmarks_3d=xyz - xyz[WRIST],
                    handedness=label,  # type: ignore[arg-type]
                    score=float(cats[0].score),
                    image_size=(w, h),
                )
            )
        return out

    def _to_frame(
        self, result: object | None, t: float, size: tuple[int, int]
    ) -> tuple[HandFrame | None, int]:
        """MediaPipe result -> (the configured hand or None, number of other hands seen)."""
        best: HandFrame | None = None
        others = 0
        for f in self._frames(result, t, size):
            if self.config.hand != "any" and f.handedness != self.config.hand:
                others += 1
            elif best is None or f.score > best.score:
                best = f
        return best, others
