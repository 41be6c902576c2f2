#!/usr/bin/env bash
# One-time (idempotent) set-up on a fresh machine with only Python: a virtual environment in
# .venv with torch, touchlab, its test tools, Stable-Baselines3 (the rl extra: train-policy and its tests) and the example plugins.
#
# Which torch build (before touchlab, so pip never picks one for it):
#   TORCH=cpu   (default) the CPU build: a wheel already on this machine's disk (pip's find-links, as on
#               the machines touchlab is tested on), else from https://download.pytorch.org/whl/cpu
#   TORCH=cuda  PyPI's default build (CUDA on Linux x86-64: several GB)
#   TORCH=none  keep the torch already in the venv (or let touchlab's requirement pick one)
# TORCH_VERSION (default 2.13.0, the tested one) and TORCH_INDEX_URL (e.g.
# https://download.pytorch.org/whl/cu126) override the version and where it comes from; VENV (default
# .venv) is the environment's folder.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}
TORCH=${TORCH:-cpu}
TORCH_VERSION=${TORCH_VERSION:-2.13.0}
TORCH_INDEX_URL=${TORCH_INDEX_URL:-}
CPU_INDEX_URL=https://download.pytorch.org/whl/cpu

if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating $VENV with $($PYTHON --version)"
  "$PYTHON" -m venv "$VENV"
fi
PIP="$VENV/bin/python -m pip"
$PIP install --quiet --upgrade pip

case "$TORCH" in
  cpu)
    if [ -n "$TORCH_INDEX_URL" ]; then
      $PIP install --quiet "torch==$TORCH_VERSION" --index-url "$TORCH_INDEX_URL"
    elif ! $PIP install --quiet --no-index --no-deps "torch==$TORCH_VERSION" 2>/dev/null; then
      echo "[setup] torch $TORCH_VERSION is not on this disk: installing the CPU build from $CPU_INDEX_URL"
      $PIP install --quiet "torch==$TORCH_VERSION" --index-url "$CPU_INDEX_URL"
    fi ;;
  cuda)
    $PIP install --quiet "torch==$TORCH_VERSION" ${TORCH_INDEX_URL:+--index-url "$TORCH_INDEX_URL"} ;;
  none) ;;
  *)
    echo "[setup] TORCH=$TORCH is not a choice: use TORCH=cpu (the default), TORCH=cuda or TORCH=none" >&2
    exit 2 ;;
esac
$PIP install --quiet -e ".[test,rl]" -e plugins/touchlab-example -e plugins/touchlab-gelsight -e plugins/touchlab-objects-extra

# MuJoCo renders offscreen through EGL (falling back to OSMesa); install Mesa's libraries if absent.
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "[setup] installing Mesa EGL/OSMesa for headless MuJoCo rendering"
    apt-get update -qq && apt-get install -y -qq libegl1 libgl1 libgl1-mesa-dri libosmesa6 >/dev/null
  else
    echo "[setup] warning: libEGL not found; install Mesa (libegl1 libgl1-mesa-dri) for the depth-camera path" >&2
  fi
fi
echo "[setup] ready in $VENV: $("$VENV/bin/python" -c 'import touchlab, torch, mujoco; print("touchlab", touchlab.__version__, "| torch", torch.__version__, "| mujoco", mujoco.__version__)')"
