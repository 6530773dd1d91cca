"""`collect calibrate-camera` on synthetic board images rendered with a known K."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from mink.lie import SO3

from collect.calibrate_camera import Board

REPO = Path(__file__).resolve().parents[2]
K_TRUE = np.array([[820.0, 0.0, 652.0], [0.0, 820.0, 355.0], [0.0, 0.0, 1.0]])
SIZE = (1280, 720)
PPS = 60  # board image pixels per square


def _render(board: Board, folder: Path, n: int, seed: int = 0) -> None:
    """n views of the board, each a homography K [r1 r2 t] S of the board image."""
    rng = np.random.default_rng(seed)
    art = board.image(PPS)
    offset = PPS if board.kind == "charuco" else 2 * PPS  # board image px of object (0, 0)
    s = board.square / PPS
    to_metric = np.array([[s, 0, -offset * s], [0, s, -offset * s], [0, 0, 1.0]])
    centre = np.array([board.cols, board.rows]) * board.square / 2
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        axis = rng.normal(size=3)
        axis[2] *= 0.3
        rot = SO3.exp(axis / np.linalg.norm(axis) * rng.uniform(0.2, 0.7)).as_matrix()
        t = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.03, 0.03), rng.uniform(0.45, 0.65)])
        t = t - rot @ np.array([*centre, 0.0])  # the board's centre at t
        h = K_TRUE @ np.column_stack([rot[:, 0], rot[:, 1], t]) @ to_metric
        img = cv2.warpPerspective(art, h, SIZE, flags=cv2.INTER_AREA, borderValue=150)
        img = cv2.GaussianBlur(img, (3, 3), 0.7)
        img = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
        cv2.imwrite(str(folder / f"view_{i:02d}.png"), img)


def _calibrate(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "collect", "calibrate-camera", *args]
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    "kind, cols, rows", [("checkerboard", 9, 6), ("charuco", 8, 6)], ids=["checkerboard", "charuco"]
)
def test_board_calibration_recovers_the_focal_within_1_percent(tmp_path, kind, cols, rows):
    board = Board(kind, cols, rows, 0.03, None, "DICT_4X4_50")
    _render(board, tmp_path / "views", 14)
    out = tmp_path / "cam.json"
    r = _calibrate(
        "--source", f"images:{tmp_path / 'views'}", "--board", kind, "--cols", str(cols),
        "--rows", str(rows), "--square", "0.03", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    k = json.loads(out.read_text())
    assert (k["width"], k["height"]) == SIZE
    for got, true in ((k["fx"], 820.0), (k["fy"], 820.0)):
        assert abs(got - true) / true < 0.01, k
    assert abs(k["cx"] - 652.0) < 10 and abs(k["cy"] - 355.0) < 10, k
    # and `collect --intrinsics` reads it
    from collect.session import load_intrinsics

    assert load_intrinsics(out).fx == pytest.approx(k["fx"])


def test_no_board_in_view_is_a_clear_error(tmp_path):
    (tmp_path / "views").mkdir()
    cv2.imwrite(str(tmp_path / "views" / "grey.png"), np.full((480, 640), 128, np.uint8))
    r = _calibrate("--source", f"images:{tmp_path / 'views'}", "--out", str(tmp_path / "k.json"))
    assert r.returncode == 2
    assert "found in 0 of 1 images" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "k.json").exists()
    r = _calibrate("--source", f"images:{tmp_path / 'missing'}")
    assert r.returncode == 2 and "no such folder" in r.stderr
