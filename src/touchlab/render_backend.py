"""The MuJoCo rendering backend for this platform, chosen before MuJoCo is imported.

Headless Linux renders offscreen through EGL, or OSMesa where no EGL library is installed; macOS
and Windows keep MuJoCo's own default (EGL does not exist there). A ``MUJOCO_GL`` the user set is
always respected.
"""
from __future__ import annotations

import ctypes.util
import os
import sys


def linux_backend() -> str:
    """``egl`` when libEGL is installed, else ``osmesa`` when libOSMesa is, else ``egl`` (its error names the fix)."""
    if ctypes.util.find_library("EGL"):
        return "egl"
    if ctypes.util.find_library("OSMesa"):
        return "osmesa"
    return "egl"


def choose_mujoco_gl() -> str | None:
    """Set ``MUJOCO_GL`` (and PyOpenGL's platform to match) unless the user did; returns the backend in use."""
    if "MUJOCO_GL" not in os.environ and sys.platform.startswith("linux"):
        os.environ["MUJOCO_GL"] = linux_backend()
    backend = os.environ.get("MUJOCO_GL")
    if backend in ("egl", "osmesa"):
        os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    return backend
