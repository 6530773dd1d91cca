"""Shared test fixtures: the one place that finds the real test data (DESIGN.md).

The data is in the repository, `tests/data/` (the real hand video with its licence and source
note), so every clone runs every test; `$OAT_TEST_DATA` points elsewhere first (an override),
and `../shared/data` beside the repo is still searched last. Where a file is absent the tests
that need it are skipped with the reason; with `OAT_REQUIRE_TEST_DATA=1` (CI) they fail instead.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
HUMAN_HAND_VIDEO = "human_hand_video.mp4"  # a real right hand, 621 frames, 1280x720, 30 fps


def data_dirs() -> list[Path]:
    """Where test data is looked for, in order: `$OAT_TEST_DATA`, `tests/data`, `../shared/data`."""
    dirs = []
    if os.environ.get("OAT_TEST_DATA"):
        dirs.append(Path(os.environ["OAT_TEST_DATA"]))
    dirs.append(REPO_ROOT / "tests" / "data")
    dirs.append(REPO_ROOT.parent / "shared" / "data")
    return dirs


def find_test_data(name: str) -> Path:
    """Path of the test-data file `name`; skips the calling test (fails under CI) if absent."""
    for d in data_dirs():
        if (d / name).is_file():
            return d / name
    where = ", ".join(str(d) for d in data_dirs())
    msg = (
        f"test data {name!r} not found in {where}; put it there or set OAT_TEST_DATA to its folder"
    )
    if os.environ.get("OAT_REQUIRE_TEST_DATA") == "1":
        pytest.fail(msg + " (OAT_REQUIRE_TEST_DATA=1, so this is a failure)", pytrace=False)
    pytest.skip(msg)


@pytest.fixture(scope="session")
def human_hand_video() -> Path:
    """The real right-hand video (1280x720, 30 fps, 621 frames)."""
    return find_test_data(HUMAN_HAND_VIDEO)


@pytest.fixture(scope="session")
def test_data():
    """`find_test_data` as a fixture: `test_data("name.ext") -> Path` (skips/fails if absent)."""
    return find_test_data
