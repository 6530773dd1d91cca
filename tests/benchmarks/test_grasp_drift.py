"""`benchmarks.grasp_drift` runs as documented and prints one row per pipeline focal; its
measure is the stabiliser's own wrist speed, so a closing hand (the drift) reads faster than
the same hand at rest, over the same seeds."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import grasp_drift


def test_grasp_drift_prints_a_row_per_focal(capsys):
    assert grasp_drift.main(["--closures", "2"]) == 0
    rows = [
        r
        for r in capsys.readouterr().out.splitlines()
        if r.startswith("| guess") or r.startswith("| exact")
    ]
    assert [r.split("|")[1].strip() for r in rows] == ["guess", "exact"]


def test_closing_reads_faster_than_rest():
    closing, rest = grasp_drift.peaks("ur5e_2f85", exact=True, closures=6)
    assert np.median(closing) > np.median(rest)


def test_bad_count_is_one_clear_line():
    with pytest.raises(SystemExit, match="--closures must be >= 1"):
        grasp_drift.main(["--closures", "0"])
