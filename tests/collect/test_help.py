"""`collect --help` and its subcommands' help, run as a person does: every command answers,
shows the defaults that tell the reader something, and none of argparse's empty ones."""

from __future__ import annotations

import re
import subprocess

import pytest


def _help(*cmd: str) -> str:
    r = subprocess.run(["collect", *cmd, "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize("cmd", [(), ("bench",), ("merge",), ("repair",), ("calibrate-camera",)])
def test_every_command_has_a_help_without_empty_defaults(cmd):
    text = _help(*cmd)
    assert text.startswith("usage: collect")
    assert "(default: None)" not in text and "(default: False)" not in text
    assert not re.search(r"default: \d+\.\d{5,}", text)  # no 0.3333333333333333


def test_collect_help_names_the_readme_defaults():
    """README: `make collect` records 3 stack demonstrations; the loop runs at 30 Hz."""
    text = " ".join(_help().split())  # argparse wraps lines
    assert "--episodes EPISODES episodes to keep (default: 3)" in text
    assert "the task to record (default: stack)" in text
    assert "(default: 30)" in text.split("--fps FPS")[-1][:80]  # the option, not the usage
