"""`python -m benchmarks.report --only`: reruns one section in place, leaves the others alone."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = "# Benchmarks\n\n<!-- section: env -->\nENV TABLE\n<!-- /section: env -->\n\n" + (
    "<!-- section: accuracy -->\nOLD ACCURACY\n<!-- /section: accuracy -->\n\ntail\n"
)


def _report(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "benchmarks.report", *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_only_replaces_the_named_section(tmp_path: Path) -> None:
    out = tmp_path / "README.md"
    out.write_text(PAGE)
    r = _report("--only", "accuracy", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr
    page = out.read_text()
    assert "OLD ACCURACY" not in page
    assert page.startswith("# Benchmarks\n\n<!-- section: env -->\nENV TABLE\n")
    assert page.endswith("<!-- /section: accuracy -->\n\ntail\n")
    body = re.search(r"<!-- section: accuracy -->\n(.*)<!-- /section: accuracy -->", page, re.S)
    assert body is not None
    # the regenerated table: the exact-label rows are labelled sanity checks
    assert "| Exact labels, precise calibration | sanity check |" in body.group(1)
    assert "| Noisy labels, calibration from one image | result |" in body.group(1)


def test_only_refuses_a_page_without_markers_and_unknown_sections(tmp_path: Path) -> None:
    out = tmp_path / "README.md"
    out.write_text("# Benchmarks\n\nno markers\n")
    r = _report("--only", "accuracy", "--quick", "--out", str(out))
    assert r.returncode != 0
    assert "no '<!-- section: accuracy -->'" in r.stderr and "make bench" in r.stderr
    assert out.read_text() == "# Benchmarks\n\nno markers\n"  # untouched
    r = _report("--only", "nope", "--out", str(out))
    assert r.returncode != 0 and "unknown section(s) ['nope']" in r.stderr


def test_a_full_run_keeps_hand_written_text_and_appends_new_sections() -> None:
    """`make bench` (no --only) replaces each marked section in place; the analyses written by
    hand between sections stay, and a section the page lacks lands at the end."""
    from benchmarks.report import merge_page

    page = PAGE.replace("\ntail\n", "\n### Traces (hand-written)\nkept\n\ntail\n")
    out = merge_page(page, [("env", "NEW ENV"), ("il", "IL TABLE")])
    assert (
        "ENV TABLE" not in out and "<!-- section: env -->\nNEW ENV\n<!-- /section: env -->" in out
    )
    assert "OLD ACCURACY" in out  # not regenerated: left as it was
    assert "### Traces (hand-written)\nkept\n\ntail\n" in out
    assert out.endswith("tail\n\n<!-- section: il -->\nIL TABLE\n<!-- /section: il -->\n")
    # idempotent: a second run finds its own markers instead of appending again
    again = merge_page(out, [("env", "NEW ENV"), ("il", "IL TABLE")])
    assert again == out
    assert (
        merge_page("", [("header", "# B")])
        == "<!-- section: header -->\n# B\n<!-- /section: header -->\n"
    )
