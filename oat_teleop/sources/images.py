"""`images:DIR`: one item per image file in a folder, in sorted name order, IMAGE mode."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2

from oat_teleop.sources.base import HandSource
from oat_teleop.sources.detector import DetectorConfig, HandDetector, as_rgb
from oat_teleop.types import CameraIntrinsics, HandFrame

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".webp", ".tif", ".tiff")


class ImageFolderSource(HandSource):
    """Each image file in `folder` (suffixes `IMAGE_SUFFIXES`, sorted by name) -> one item.

    Images are independent stills, so the detector runs in IMAGE mode (a given config's mode
    is overridden). t = item index / fps [s]. `last_path` names the file of the last item.
    Raises ValueError for a missing/empty folder and, when reached, an unreadable image file.
    """

    def __init__(
        self,
        folder: str | Path,
        detector: DetectorConfig | None = None,
        intrinsics: CameraIntrinsics | None = None,
        fps: float = 30.0,
    ) -> None:
        super().__init__(intrinsics)
        folder = Path(folder)
        if not folder.is_dir():
            raise ValueError(f"image folder {folder} does not exist")
        self.paths = sorted(
            p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES
        )
        if not self.paths:
            raise ValueError(f"image folder {folder} has no image files ({IMAGE_SUFFIXES})")
        if fps <= 0:
            raise ValueError(f"fps must be positive, got {fps}")
        first = cv2.imread(str(self.paths[0]), cv2.IMREAD_UNCHANGED)
        if first is not None:  # the size is known before the first item (default intrinsics)
            self.image_size = (first.shape[1], first.shape[0])
        cfg = dataclasses.replace(detector or DetectorConfig(), mode="image")
        self._detector = HandDetector(cfg)
        self._fps = fps
        self.last_path: Path | None = None

    def _next(self) -> HandFrame | None:
        i = self.frames_read
        if i >= len(self.paths):
            raise StopIteration
        path = self.paths[i]
        bgr = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if bgr is None:
            raise ValueError(f"cannot read image {path}: corrupt or not an image")
        if bgr.dtype != "uint8":  # 16-bit PNG/TIFF
            bgr = (bgr / 257).astype("uint8")
        rgb = as_rgb(bgr, "bgr")
        t = i / self._fps
        self.last_path, self.last_t = path, t
        self.image_size = (rgb.shape[1], rgb.shape[0])
        self.last_image = rgb[:, ::-1] if self._detector.config.mirrored else rgb
        return self._detector.read(rgb, t)

    def _close(self) -> None:
        self._detector.close()
