"""touchlab: tactile-robotics experiments with a simulated TacTip, edge-pose CNNs and contour following."""
from touchlab.render_backend import choose_mujoco_gl

# MuJoCo reads MUJOCO_GL at import time: choose the backend before anything imports mujoco.
choose_mujoco_gl()

__version__ = "0.1.0"
