"""The test-data helper (tests/conftest.py): found, skipped, or failed under CI."""

from __future__ import annotations

import pytest


def test_found_through_oat_test_data(test_data, tmp_path, monkeypatch) -> None:
    (tmp_path / "clip.mp4").write_bytes(b"x")
    monkeypatch.setenv("OAT_TEST_DATA", str(tmp_path))
    assert test_data("clip.mp4") == tmp_path / "clip.mp4"


def test_absent_skips_with_the_reason_or_fails_under_ci(test_data, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("OAT_TEST_DATA", str(tmp_path))
    monkeypatch.delenv("OAT_REQUIRE_TEST_DATA", raising=False)
    with pytest.raises(pytest.skip.Exception, match=r"'missing.mp4' not found in .*OAT_TEST_DATA"):
        test_data("missing.mp4")
    monkeypatch.setenv("OAT_REQUIRE_TEST_DATA", "1")
    with pytest.raises(pytest.fail.Exception, match="OAT_REQUIRE_TEST_DATA=1"):
        test_data("missing.mp4")


def test_the_shared_video_is_the_documented_one(human_hand_video) -> None:
    import cv2

    cap = cv2.VideoCapture(str(human_hand_video))
    try:
        size = (cap.get(cv2.CAP_PROP_FRAME_WIDTH), cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        assert size == (1280, 720)
        assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(30.0)
        assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == 621
    finally:
        cap.release()


def test_the_video_ships_in_the_repository_with_its_licence(test_data, monkeypatch) -> None:
    """A clone anywhere (no ../shared/data, no $OAT_TEST_DATA) finds the video in tests/data."""
    from pathlib import Path

    monkeypatch.delenv("OAT_TEST_DATA", raising=False)
    path = test_data("human_hand_video.mp4")
    assert path == Path(__file__).resolve().parents[2] / "data" / "human_hand_video.mp4"
    assert "MIT" in (path.parent / "human_hand_video.LICENSE").read_text()
    assert "dex-retargeting" in (path.parent / "human_hand_video.SOURCE").read_text()
