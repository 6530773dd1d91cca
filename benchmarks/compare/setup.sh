#!/usr/bin/env bash
# The reference simulators' own venv (robosuite 1.5.2 needs mujoco < 3.10; ours uses 4.x), for
# benchmarks/bench_envs.py's comparison table. About a minute from PyPI; idempotent.
set -euo pipefail
cd "$(dirname "$0")"
if [ ! -x .venv/bin/python ]; then
    uv venv --quiet --python 3.12 .venv
fi
VIRTUAL_ENV="$PWD/.venv" uv pip install --quiet "robosuite==1.5.2" "gym-hil==0.1.14" "mujoco<3.10"
echo "[compare] ready: $PWD/.venv/bin/python reference_envs.py" >&2
