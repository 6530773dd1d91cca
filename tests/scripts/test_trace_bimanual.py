"""scripts/trace_bimanual.py run the way its page documents it: the per-seed table from real
episodes, the per-phase times summed from phase starts, and a wrong --model refused."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

import trace_bimanual  # noqa: E402


def run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "scripts/trace_bimanual.py", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_expert_row_is_the_env_s_own_success() -> None:
    """The scripted expert on Handover seed 0 (it succeeds: tests/envs' expert test) is one
    table row with its success, and the phase summary names the plan's phases."""
    r = run("--task", "Handover", "--seeds", "0", "--expert")
    assert r.returncode == 0, r.stderr[-2000:]
    rows = [line for line in r.stdout.splitlines() if line.startswith("| Handover | 0 |")]
    assert len(rows) == 1 and "| yes |" in rows[0]
    assert "Handover: 1/1" in r.stdout
    assert "'arm0_above'" in r.stdout and "'arm1_release'" in r.stdout


def test_phase_times_sum_every_visit_of_a_phase_over_the_successes() -> None:
    ok = {"ok": True, "steps": 300, "phases": [("a", 0.0), ("b", 2.0), ("a", 5.0), ("c", 6.0)]}
    ok2 = {"ok": True, "steps": 150, "phases": [("a", 0.0), ("c", 1.0)]}
    failed = {"ok": False, "steps": 900, "phases": [("a", 0.0)]}
    # episode 1: a 2 + 1 = 3 s, b 3 s, c 10 - 6 = 4 s; episode 2: a 1 s, b 0, c 4 s
    assert trace_bimanual.phase_times([ok, ok2, failed]) == {"a": 2.0, "b": 1.5, "c": 4.0}


def test_an_unknown_model_field_is_one_line_and_exit_2() -> None:
    r = run("--seeds", "0", "--model", "reaction_time=0")
    assert r.returncode == 2
    assert "--model 'reaction_time=0': want FIELD=NUMBER" in r.stderr.strip().splitlines()[-1]
