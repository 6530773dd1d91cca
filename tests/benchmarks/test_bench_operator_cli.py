"""benchmarks.bench_operator's overrides: a wrong field is one clear line and exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    ("flag", "item", "hint"),
    [("--model", "alignment_rang_m=0", "alignment_range_m"), ("--error", "x=1", "rotation")],
)
def test_an_unknown_override_field_is_refused_with_the_valid_ones(flag, item, hint):
    r = subprocess.run(
        [sys.executable, "-m", "benchmarks.bench_operator", "--seeds", "1", flag, item],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    last = r.stderr.strip().splitlines()[-1]
    assert f"{flag} {item!r}: want FIELD=NUMBER" in last and hint in last
