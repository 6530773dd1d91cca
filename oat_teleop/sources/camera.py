"""OpenCV capture sources: a webcam (`webcam[:N]`) and a video file (`video:PATH`)."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from oat_teleop.sources.base import HandSource
from oat_teleop.sources.detector import DetectorConfig, HandDetector, as_rgb
from oat_teleop.types import CameraIntrinsics, HandFrame

log = logging.getLogger(__name__)


class _CaptureSource(HandSource):
    """Reads BGR frames from a `cv2.VideoCapture` and runs the detector on each."""

    def __init__(
        self,
        cap: cv2.VideoCapture,
        detector: HandDetector | DetectorConfig | None,
        intrinsics: CameraIntrinsics | None,
    ) -> None:
        super().__init__(intrinsics)
        self._cap = cap
        if isinstance(detector, HandDetector):
            self._detector, self._owns_detector = detector, False
        else:
            self._detector, self._owns_detector = HandDetector(detector), True
        w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.image_size = (w, h) if w > 0 and h > 0 else None
        self._mirrored = self._detector.config.mirrored

    def _read(self) -> tuple[NDArray, float] | None:
        raise NotImplementedError

    def _next(self) -> HandFrame | None:
        got = self._read()
        if got is None:
            raise StopIteration
        bgr, t = got
        rgb = as_rgb(bgr, "bgr")
        self.image_size = (rgb.shape[1], rgb.shape[0])
        # the detector un-mirrors the landmarks; show the image in the same geometry
        self.last_image = rgb[:, ::-1] if self._mirrored else rgb
        self.last_t = t
        return self._detector.read(rgb, t)

    def _close(self) -> None:
        self._cap.release()
        if self._owns_detector:
            self._detector.close()


class VideoSource(_CaptureSource):
    """`video:PATH`: every frame of a video file, t = frame index / fps [s], VIDEO mode.

    Args:
        path: the video file.
        detector: a `HandDetector` (shared, not closed here) or a `DetectorConfig`.
        intrinsics: camera intrinsics if known (else the default guess).
        stride: use every `stride`-th frame (t still follows the file's frame index).
        max_frames: stop after this many items (None: the whole file).
    Raises:
        ValueError: the file is missing, cannot be opened, or has no decodable frame.
    """

    def __init__(
        self,
        path: str | Path,
        detector: HandDetector | DetectorConfig | None = None,
        intrinsics: CameraIntrinsics | None = None,
        stride: int = 1,
        max_frames: int | None = None,
    ) -> None:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"video file {path} does not exist")
        if stride < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        cap = cv2.VideoCapture(str(path))
        if not cap.isOpened():
            raise ValueError(f"cannot open video {path}: not a video file OpenCV can decode")
        ok, first = cap.read()
        if not ok or first is None:
            cap.release()
            raise ValueError(f"video {path} has no decodable frame (corrupt or empty file)")
        fps = cap.get(cv2.CAP_PROP_FPS)
        self.path = path
        self.fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else 30.0
        self.frame_count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        self._pending: NDArray | None = first
        self._index = 0
        self._stride = stride
        self._max = max_frames
        super().__init__(cap, detector, intrinsics)

    def _read(self) -> tuple[NDArray, float] | None:
        if self._max is not None and self.frames_read >= self._max:
            return None
        if self._pending is not None:
            frame, self._pending = self._pending, None
        else:
            for _ in range(self._stride - 1):
                if not self._cap.grab():
                    return None
                self._index += 1
            ok, frame = self._cap.read()
            if not ok or frame is None:
                return None
            self._index += 1
        return frame, self._index / self.fps


class WebcamSource(_CaptureSource):
    """`webcam[:N]`: a live OpenCV camera, t = time.monotonic() [s], VIDEO mode by default.

    Args:
        index: camera index (0 = the default camera).
        width, height: requested resolution [px] (the camera may pick another; see image_size).
        fps: requested frame rate [Hz].
        detector: a `HandDetector` or a `DetectorConfig` (`mirrored=True` for selfie cameras).
        intrinsics: camera intrinsics if known (else the default guess).
        backend: an OpenCV `cv2.CAP_*` API preference.
    Raises:
        RuntimeError: the camera does not open or delivers no first frame.
    When the camera is lost mid-stream (a read fails) the iterator ends cleanly (`lost` is True).
    """

    def __init__(
        self,
        index: int = 0,
        width: int | None = 1280,
        height: int | None = 720,
        fps: float | None = 30.0,
        detector: HandDetector | DetectorConfig | None = None,
        intrinsics: CameraIntrinsics | None = None,
        backend: int = cv2.CAP_ANY,
        capture: cv2.VideoCapture | None = None,
    ) -> None:
        if index < 0:
            raise ValueError(f"camera index must be >= 0, got {index}")
        cap = capture if capture is not None else cv2.VideoCapture(index, backend)
        if not cap.isOpened():
            cap.release()
            raise RuntimeError(
                f"camera {index} did not open. Check that a camera is connected and not used by "
                "another program, try another index (webcam:1, ...), or use video:PATH / "
                "replay:PATH / synthetic:<task> on a machine without a camera"
            )
        if width:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        if height:
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        if fps:
            cap.set(cv2.CAP_PROP_FPS, fps)
        ok, first = cap.read()
        if not ok or first is None:
            cap.release()
            raise RuntimeError(f"camera {index} opened but delivered no frame")
        self.index = index
        self.lost = False
        self._pending: NDArray | None = first
        self._t_pending = time.monotonic()
        super().__init__(cap, detector, intrinsics)

    def _read(self) -> tuple[NDArray, float] | None:
        if self._pending is not None:
            frame, self._pending = self._pending, None
            return frame, self._t_pending
        ok, frame = self._cap.read()
        if not ok or frame is None:
            self.lost = True
            log.warning("camera %d stopped delivering frames; ending the stream", self.index)
            return None
        return frame, time.monotonic()
