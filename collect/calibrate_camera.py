"""`collect calibrate-camera`: camera intrinsics from a printed checkerboard or ChArUco board.

    frames (webcam:N | video:FILE | images:DIR) ─▶ board corners (OpenCV) ─▶ cv2.calibrateCamera
        ─▶ --out intrinsics JSON {fx, fy, cx, cy, width, height, ...} for `collect --intrinsics`

The standard way (Zhang's method): 10-20 views of a flat board at different tilts and
positions. Print the board (`--print-board board.png` writes one), measure a square with a
ruler and pass it as `--square` [m] (the focal length does not depend on it; the board poses
do). Hand-based self-calibration (`collect --calibrate`) stays for when no board is at hand.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from collect.help_format import HelpFormatter

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="collect calibrate-camera",
        description="Calibrate a camera from views of a printed checkerboard or ChArUco board "
        "(OpenCV) and write the intrinsics JSON that `collect --intrinsics` reads.",
        formatter_class=HelpFormatter,
    )
    p.add_argument("--source", default="webcam:0", help="webcam[:N], video:FILE or images:DIR")
    p.add_argument("--board", choices=("checkerboard", "charuco"), default="checkerboard")
    p.add_argument(
        "--cols", type=int, default=9, help="checkerboard: inner corners across; charuco: squares"
    )
    p.add_argument(
        "--rows", type=int, default=6, help="checkerboard: inner corners down; charuco: squares"
    )
    p.add_argument("--square", type=float, default=0.025, help="square side [m]")
    p.add_argument("--marker", type=float, default=None, help="charuco marker side [m] (0.7 sq)")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="charuco ArUco dictionary")
    p.add_argument("--views", type=int, default=20, help="views to use (spread over the input)")
    p.add_argument("--min-views", type=int, default=6, help="fewest views to calibrate from")
    p.add_argument("--width", type=int, default=1280, help="webcam width [px]")
    p.add_argument("--height", type=int, default=720, help="webcam height [px]")
    p.add_argument("--seconds", type=float, default=60.0, help="webcam: stop looking after")
    p.add_argument("--out", type=Path, default=Path("intrinsics.json"), help="output JSON")
    p.add_argument("--print-board", type=Path, default=None, help="write a board PNG and exit")
    return p


class Board:
    """The board's geometry and its detector: `detect(gray) -> (image pts (N, 2), object pts
    (N, 3)) or None`."""

    def __init__(self, kind: str, cols: int, rows: int, square: float, marker: float | None, dic):
        if cols < 2 or rows < 2 or not square > 0:
            raise ValueError(
                f"need --cols, --rows >= 2 and --square > 0, got {cols}, {rows}, {square}"
            )
        self.kind, self.cols, self.rows, self.square = kind, cols, rows, square
        if kind == "checkerboard":
            grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2)
            self.object_points = np.hstack([grid * square, np.zeros((len(grid), 1))]).astype(
                np.float32
            )
            return
        if not hasattr(cv2, "aruco"):
            raise RuntimeError("this OpenCV has no cv2.aruco; use --board checkerboard")
        name = str(dic)
        if not hasattr(cv2.aruco, name):
            raise ValueError(f"unknown ArUco dictionary {name!r} (e.g. DICT_4X4_50, DICT_5X5_100)")
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        marker = 0.7 * square if marker is None else marker
        if not 0 < marker < square:
            raise ValueError(f"--marker must be in (0, --square), got {marker}")
        self.board = cv2.aruco.CharucoBoard((cols, rows), square, marker, dictionary)
        self.detector = cv2.aruco.CharucoDetector(self.board)

    def image(self, px_per_square: int = 100) -> NDArray:
        """The printable board (uint8 gray) with a one-square white margin."""
        if self.kind == "charuco":
            size = (self.cols * px_per_square, self.rows * px_per_square)
            img = self.board.generateImage(size)
        else:
            sq = np.indices((self.rows + 1, self.cols + 1)).sum(0) % 2
            img = np.kron(1 - sq, np.ones((px_per_square, px_per_square))).astype(np.uint8) * 255
        return cv2.copyMakeBorder(img, *(px_per_square,) * 4, cv2.BORDER_CONSTANT, value=255)

    def detect(self, gray: NDArray) -> tuple[NDArray, NDArray] | None:
        if self.kind == "checkerboard":
            flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
            ok, corners = cv2.findChessboardCorners(gray, (self.cols, self.rows), flags)
            if not ok:
                return None
            crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
            corners = cv2.cornerSubPix(gray, corners, (7, 7), (-1, -1), crit)
            return corners.reshape(-1, 2), self.object_points
        corners, ids, _, _ = self.detector.detectBoard(gray)
        if ids is None or len(ids) < 6:
            return None
        obj, img = self.board.matchImagePoints(corners, ids)
        return img.reshape(-1, 2), obj.reshape(-1, 3)


def frames(spec: str, width: int, height: int, seconds: float) -> Iterator[NDArray]:
    """BGR frames of webcam[:N], video:FILE or images:DIR."""
    kind, _, arg = spec.partition(":")
    if kind == "images":
        folder = Path(arg)
        if not folder.is_dir():
            raise FileNotFoundError(f"--source {spec}: no such folder")
        files = sorted(f for f in folder.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise ValueError(f"--source {spec}: no images ({', '.join(IMAGE_SUFFIXES)}) in it")
        for f in files:
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            if img is None:
                raise ValueError(f"--source {spec}: cannot read {f.name} as an image")
            yield img
        return
    if kind == "video":
        if not Path(arg).is_file():
            raise FileNotFoundError(f"--source {spec}: no such file")
        cap = cv2.VideoCapture(arg)
    elif kind == "webcam":
        try:
            index = int(arg) if arg else 0
        except ValueError:
            raise ValueError(f"webcam index must be an integer, got {arg!r}") from None
        cap = cv2.VideoCapture(index)
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
    else:
        raise ValueError(f"--source must be webcam[:N], video:FILE or images:DIR, got {spec!r}")
    if not cap.isOpened():
        raise RuntimeError(f"--source {spec}: could not open it")
    t0 = time.monotonic()
    try:
        while kind != "webcam" or time.monotonic() - t0 < seconds:
            ok, img = cap.read()
            if not ok:
                return
            yield img
    finally:
        cap.release()


def calibrate(
    images: Iterator[NDArray], board: Board, views: int, min_views: int, stride_video: int = 1
) -> dict:
    """Detect the board in the images, keep up to `views` spread-out detections, and run
    cv2.calibrateCamera. Returns the intrinsics dict (plus rms_px, views, distortion)."""
    found: list[tuple[NDArray, NDArray]] = []
    size = None
    seen = 0
    for k, img in enumerate(images):
        if k % stride_video:
            continue
        seen += 1
        gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
        if size is None:
            size = (gray.shape[1], gray.shape[0])
        elif (gray.shape[1], gray.shape[0]) != size:
            raise ValueError(f"images differ in size: {size} and {gray.shape[1::-1]}")
        det = board.detect(gray)
        if det is not None:
            found.append(det)
    if len(found) < min_views:
        raise ValueError(
            f"the board was found in {len(found)} of {seen} images; need at least {min_views}. "
            "Check --board/--cols/--rows (inner corners for a checkerboard), light, focus, and "
            "show the whole board at several tilts"
        )
    if len(found) > views:  # spread the kept views over the input
        found = [found[i] for i in np.linspace(0, len(found) - 1, views).round().astype(int)]
    obj = [o.astype(np.float32) for _, o in found]
    img = [i.astype(np.float32) for i, _ in found]
    rms, k, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return {
        "fx": float(k[0, 0]),
        "fy": float(k[1, 1]),
        "cx": float(k[0, 2]),
        "cy": float(k[1, 2]),
        "width": int(size[0]),
        "height": int(size[1]),
        "rms_px": float(rms),
        "views": len(found),
        "distortion": [float(v) for v in np.ravel(dist)],
    }


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        board = Board(args.board, args.cols, args.rows, args.square, args.marker, args.dictionary)
        if args.print_board is not None:
            cv2.imwrite(str(args.print_board), board.image())
            print(f"calibrate-camera: wrote the board to {args.print_board}", file=sys.stderr)
            return 0
        result = calibrate(
            frames(args.source, args.width, args.height, args.seconds),
            board,
            args.views,
            args.min_views,
            stride_video=1 if args.source.startswith("images") else 5,
        )
    except (FileNotFoundError, ValueError, RuntimeError) as e:
        print(f"collect calibrate-camera: error: {e}", file=sys.stderr)
        return 2
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"calibrate-camera: fx={result['fx']:.1f} fy={result['fy']:.1f} cx={result['cx']:.1f} "
        f"cy={result['cy']:.1f} px ({result['width']}x{result['height']}), reprojection "
        f"{result['rms_px']:.2f} px rms over {result['views']} views -> {args.out}",
        file=sys.stderr,
    )
    return 0
