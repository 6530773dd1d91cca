"""`collect bench`: every task x interface cell runs its trials and the JSON/PNG are written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from collect.bench import ROW_KEYS

REPO = Path(__file__).resolve().parents[2]


def test_bench_writes_one_row_per_cell_with_the_schema(tmp_path: Path):
    out = tmp_path / "ct.json"
    cmd = [sys.executable, "-m", "collect", "bench", "--trials", "1", "--tasks", "stack,take-knife",
           "--out", str(out)]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads(out.read_text())
    cells = {(row["task"], row["interface"]) for row in rows}
    assert cells == {
        (t, i) for t in ("stack", "take-knife") for i in ("keyboard", "spacemouse", "oat")
    }
    for row in rows:
        assert set(ROW_KEYS) <= set(row)
        assert row["trials"] == 1 and row["robot"] == "ur5e_2f85"
        assert row["operator"] == "simulated"
        assert 0.0 <= row["success_rate"] <= 1.0
        if row["success_rate"] > 0:
            assert row["time_q1_s"] <= row["time_median_s"] <= row["time_q3_s"]
            assert 0 < row["time_median_s"] < 60
        else:
            assert np.isnan(row["time_median_s"])
    png = out.with_suffix(".png")
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_rejects_unknown_names(tmp_path: Path):
    cmd = [
        sys.executable,
        "-m",
        "collect",
        "bench",
        "--tasks",
        "juggle",
        "--out",
        str(tmp_path / "x"),
    ]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "valid" in r.stderr
