#!/usr/bin/env bash
# A virtual environment for dex-retargeting 0.5.0 (its pins clash with ours), for
# benchmarks/bench_dex_retargeting.py, and the hand URDFs it needs from dex-urdf.
#
#   bash benchmarks/peers/setup_dex_retargeting.sh PATH/TO/dex-urdf
#
# PATH/TO/dex-urdf: a checkout of github.com/dexsuite/dex-urdf (or $DEX_URDF). Its Shadow,
# Allegro and LEAP folders (URDF, meshes, LICENSE) are copied to benchmarks/peers/dex_urdf/
# (git-ignored). dex-retargeting imports torch without declaring it: the venv gets the same
# torch version as ours (from uv's cache when present).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
src="${1:-${DEX_URDF:-}}"
if [[ -z "$src" || ! -d "$src/robots/hands" ]]; then
  echo "usage: $0 PATH/TO/dex-urdf  (a checkout of github.com/dexsuite/dex-urdf; got '${src}')" >&2
  exit 2
fi
venv="$here/.venv-dex"
torch_version="$(cd "$repo" && uv run --no-sync python -c 'import torch; print(torch.__version__.split("+")[0])')"
[[ -x "$venv/bin/python" ]] || uv venv -q "$venv" --python 3.12
VIRTUAL_ENV="$venv" uv pip install -q "dex_retargeting==0.5.0" six "torch==$torch_version"
mkdir -p "$here/dex_urdf"
for hand in shadow_hand allegro_hand leap_hand; do
  rm -rf "$here/dex_urdf/$hand"
  cp -r "$src/robots/hands/$hand" "$here/dex_urdf/$hand"
done
"$venv/bin/python" -c "import dex_retargeting, pinocchio; print('dex-retargeting ready in $venv')"
