"""`benchmarks/bench_envs.py --step-only`, run as a user runs it (tiny sizes): the table's rows."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import oat_envs

REPO = Path(__file__).resolve().parents[2]


def test_step_table_has_both_ik_rows_per_robot_and_the_reference_runs_4_iterations() -> None:
    cmd = [sys.executable, "benchmarks/bench_envs.py", "--step-only", "--rounds", "1",
           "--steps", "10"]  # fmt: skip
    r = subprocess.run(
        cmd, cwd=REPO, capture_output=True, text=True, timeout=600,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line.split("|")[1:-1] for line in r.stdout.splitlines() if line.startswith("| ")]
    body = [[c.strip() for c in row] for row in rows[1:] if row[0].strip() != "---"]
    assert {(b[0], b[1]) for b in body} == {
        (robot, ik) for robot in oat_envs.ROBOTS for ik in ("previous (mink solve_ik x 4)", "ours")
    }
    for b in body:
        steps_cpu, iters = float(b[2]), float(b[8])
        assert steps_cpu > 0
        if b[1] == "ours":
            assert 0.0 <= iters <= 4.0
        else:
            assert iters == 4.0  # the reference never stops early
    assert "Speed-up, ours over previous" in r.stdout
