#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine: uv, the locked virtual environment, and the
# offline MediaPipe hand model. Every `make` target runs this first; a second run takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v uv >/dev/null 2>&1; then
    echo "[setup] installing uv with pip" >&2
    python3 -m pip install --quiet uv || python3 -m pip install --quiet --user uv
    export PATH="$HOME/.local/bin:$PATH"
fi

# The locked environment (Python 3.12 from .python-version; dev tools included) with the
# `distributed` extra (Ray), which `collect --workers` and its tests use. Bytecode is compiled
# at install: where PYTHONDONTWRITEBYTECODE is set (it is on our machines) nothing would ever be
# cached, and every process (each collect, eval worker and test subprocess) would compile torch,
# pandas and lerobot again, ~27 s of CPU each. Only new files are compiled on a second run.
uv sync --locked --extra distributed --compile-bytecode --quiet

# Software OpenGL for offscreen rendering: MuJoCo needs libEGL + Mesa.
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
    if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
        echo "[setup] installing Mesa EGL (apt-get)" >&2
        apt-get update -qq && apt-get install -y -qq libegl1 libgl1 libgles2 libosmesa6 >/dev/null
    else
        echo "[setup] warning: libEGL not found; install libegl1 + Mesa for offscreen rendering" >&2
    fi
fi

# The live-view key tests drive a real window with real X key events (Xvfb + xdotool), and the
# SpaceMouse driver (pyspacemouse -> easyhid) loads the hidapi library.
need=()
command -v Xvfb >/dev/null 2>&1 || need+=(xvfb)
command -v xdotool >/dev/null 2>&1 || need+=(xdotool)
ldconfig -p 2>/dev/null | grep -q 'libhidapi-hidraw.so' || need+=(libhidapi-hidraw0)
if [ ${#need[@]} -gt 0 ]; then
    if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
        echo "[setup] installing ${need[*]} (apt-get)" >&2
        apt-get update -qq && apt-get install -y -qq "${need[@]}" >/dev/null
    else
        echo "[setup] warning: missing ${need[*]}; the window/key and SpaceMouse tests skip" >&2
    fi
fi

# The MediaPipe hand model (built offline from the mediapipe==0.10.14 wheel if not cached).
if [ -f oat_teleop/sources/model.py ]; then
    uv run --quiet python -m oat_teleop.sources.model --ensure
fi
