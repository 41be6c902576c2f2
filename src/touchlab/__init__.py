"""touchlab: tactile-robotics experiments with a simulated TacTip, edge-pose CNNs and contour following."""
import os

# MuJoCo reads MUJOCO_GL at import time; default to headless EGL before anything imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

__version__ = "0.1.0"
