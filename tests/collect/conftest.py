"""A private Xvfb display and xdotool for tests that drive the live view with real X key events.

`scripts/setup.sh` installs both (apt-get). Where they are absent (a clone set up without root)
those tests are skipped with the reason; under CI (`OAT_REQUIRE_TEST_DATA=1`) they fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest


def _require(*tools: str) -> None:
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        msg = f"needs {', '.join(missing)} (scripts/setup.sh installs them with apt-get)"
        if os.environ.get("OAT_REQUIRE_TEST_DATA") == "1":
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture
def display():
    """The name of a private Xvfb display (":N"), torn down after the test."""
    _require("Xvfb", "xdotool")
    n = next(
        k
        for k in range(140, 400)
        if not Path(f"/tmp/.X11-unix/X{k}").exists() and not Path(f"/tmp/.X{k}-lock").exists()
    )
    proc = subprocess.Popen(
        ["Xvfb", f":{n}", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 30
    while not Path(f"/tmp/.X11-unix/X{n}").exists():
        assert time.monotonic() < deadline and proc.poll() is None, "Xvfb did not start"
        time.sleep(0.1)
    yield f":{n}"
    proc.terminate()
    proc.wait(10)


@pytest.fixture
def xdo(display: str) -> Callable[..., str]:
    """xdotool on the private display: `xdo("key", "space")` -> its stdout."""

    def run(*args: str) -> str:
        env = {**os.environ, "DISPLAY": display}
        return subprocess.run(
            ["xdotool", *args], env=env, check=True, capture_output=True, text=True, timeout=60
        ).stdout

    return run


@pytest.fixture
def hid(monkeypatch):
    """A fake SpaceNavigator (`hid_fake.FakeHID`) on the bus pyspacemouse enumerates."""
    import pyspacemouse.api
    from hid_fake import FakeHID

    dev = FakeHID()

    class Enumeration:  # easyhid's bus enumeration, returning the fake device
        def find(self, **_: object) -> list[FakeHID]:
            return [dev]

    monkeypatch.setattr(pyspacemouse.api, "Enumeration", Enumeration)
    return dev
