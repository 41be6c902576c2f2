"""MUJOCO_GL chosen per platform: EGL then OSMesa on Linux, MuJoCo's default elsewhere, a user's choice kept."""
from __future__ import annotations

import touchlab.render_backend as rb


def test_a_users_mujoco_gl_is_kept(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    assert rb.choose_mujoco_gl() == "glfw"
    assert "PYOPENGL_PLATFORM" not in __import__("os").environ


def test_linux_takes_egl_then_osmesa_and_macos_keeps_mujocos_default(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(rb.sys, "platform", "darwin")
    assert rb.choose_mujoco_gl() is None
    monkeypatch.setattr(rb.sys, "platform", "linux")
    monkeypatch.setattr(rb.ctypes.util, "find_library", lambda name: "libOSMesa.so.8" if name == "OSMesa" else None)
    assert rb.choose_mujoco_gl() == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.delenv("PYOPENGL_PLATFORM")
    monkeypatch.setattr(rb.ctypes.util, "find_library", lambda name: f"lib{name}.so.1")
    assert rb.choose_mujoco_gl() == "egl" and rb.os.environ["PYOPENGL_PLATFORM"] == "egl"
