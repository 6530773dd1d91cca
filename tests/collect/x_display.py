"""Helpers for the tests that drive the live view on a private X display (`conftest.py` has
the fixtures). A module of its own: `from conftest import ...` would find another folder's
conftest when the whole suite runs in one process."""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable


def first_window(xdo: Callable[..., str], proc: subprocess.Popen | None = None, timeout=300):
    """The id of the first top-level window on the display (the live view), once it exists.

    (`xdotool search --name` does not match the live view's UTF-8 title: search by class.)
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc is None or proc.poll() is None, f"exited before its window: {proc.returncode}"
        try:
            found = xdo("search", "--classname", ".").split()
        except subprocess.CalledProcessError:  # exit 1: no window yet
            found = []
        if found:
            return found[0]
        time.sleep(0.5)
    raise AssertionError(f"no window after {timeout} s")
