"""What the contact-per-step follow environments share: the render mode check, rendering the last tactile
image, ending a step (truncation at the step limit), lifting out of contact and closing the rig."""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.motion.base import Motion
from touchlab.rig import Rig
from touchlab.stop_rules import step_limit_reason


def with_channels(frame: np.ndarray) -> np.ndarray:
    """A sensor frame as ``[H, W, C]`` (a grey ``[H, W]`` frame gains a channel axis), copied."""
    return (frame[..., None] if frame.ndim == 2 else frame).copy()


class ContactFollowEnv(gym.Env):
    """A follow environment that makes one sensor contact per step with a motion plugin on a rig.

    Subclasses set ``rig``, ``motion``, ``settings`` (with ``max_steps``), ``render_mode``, ``image``, ``in_run``
    and ``steps`` and provide ``_observation`` and ``_info``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    #: The object, robot and sensor; None before ``__init__`` has built them and after :meth:`close`.
    rig: Rig | None = None
    motion: Motion
    image: np.ndarray | None = None
    in_run = False
    steps = 0

    def _check_render_mode(self, render_mode: str | None) -> None:
        """Refuse a render mode the environment does not have."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise TouchlabError(f"render_mode={render_mode!r}: must be one of {self.metadata['render_modes']} or None")

    def _step_result(self, outcome: tuple[bool, str] | None, reward: float, truth: Any, completed: bool, reason: str,
                     length: float) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """The step's return: terminated when the stop rules gave an ``outcome``, else truncated (with the step
        limit's reason, ``length`` the path's, m) once ``max_steps`` actions are spent."""
        terminated = outcome is not None
        truncated = not terminated and self.steps >= self.settings.max_steps
        if truncated:
            reason = step_limit_reason(self.settings.max_steps, self.tracker.progress, length)
        return self._observation(), float(reward), terminated, truncated, self._info(truth, completed, reason)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the last contact's tactile image as RGB ``[H, W, 3]`` uint8."""
        if self.render_mode != "rgb_array" or self.image is None:
            return None
        return self.image if self.image.shape[2] == 3 else np.repeat(self.image[..., :1], 3, axis=2)

    def close(self) -> None:
        """Lift out of contact and close the rig (sensor, robot, MuJoCo world); safe to call twice."""
        if self.rig is None:
            return
        try:
            self._finish_contact()
        finally:
            self.rig.close()
            self.rig = None

    def _finish_contact(self) -> None:
        if self.in_run and self.rig is not None:
            self.motion.end(self.rig.robot, self.rig.sensor)
            self.in_run = False
