#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine with only Python: a virtual environment in
# .venv with torch (CPU build), touchlab, its test tools and the example plugin.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}

if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
fi
PIP=".venv/bin/python -m pip"
$PIP install --quiet --upgrade pip
# torch first and pinned: 2.13.0 is the CPU build on these machines; a looser pin pulls CUDA (GBs).
$PIP install --quiet torch==2.13.0
$PIP install --quiet -e ".[test]" -e plugins/touchlab-example -e plugins/touchlab-gelsight -e plugins/touchlab-objects-extra

# MuJoCo renders offscreen through EGL (falling back to OSMesa); install Mesa's libraries if absent.
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "[setup] installing Mesa EGL/OSMesa for headless MuJoCo rendering"
    apt-get update -qq && apt-get install -y -qq libegl1 libgl1 libgl1-mesa-dri libosmesa6 >/dev/null
  else
    echo "[setup] warning: libEGL not found; install Mesa (libegl1 libgl1-mesa-dri) for the depth-camera path" >&2
  fi
fi
echo "[setup] ready: $(.venv/bin/python -c 'import touchlab, torch, mujoco; print("touchlab", touchlab.__version__, "| torch", torch.__version__, "| mujoco", mujoco.__version__)')"
