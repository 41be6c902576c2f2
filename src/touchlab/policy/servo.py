"""The paper's servo policy (Eq. 1): proportional control of (r, θ) plus a step along the tangent."""
from __future__ import annotations

import math

from touchlab.errors import TouchlabError
from touchlab.policy.base import Action, Policy


class ServoPolicy(Policy):
    """Δr = g_r (r0 − r), Δθ = g_θ (θ0 − θ), then a step Δe along the predicted tangent."""

    def __init__(self, gain_r: float = 1.0, gain_theta: float = 1.0, setpoint_r_mm: float = 0.0,
                 setpoint_theta_deg: float = 0.0, step_mm: float = 3.0, name: str = "servo") -> None:
        for key, value in {"gain_r": gain_r, "gain_theta": gain_theta}.items():
            if not math.isfinite(value) or not 0 < value <= 2:
                raise TouchlabError(f"policy {name}: {key}={value!r} must be in (0, 2] (1 = the paper)")
        if not math.isfinite(step_mm) or step_mm <= 0:
            raise TouchlabError(f"policy {name}: step_mm={step_mm!r} must be positive (the paper uses 3)")
        self.name = name
        self.gain_r, self.gain_theta = float(gain_r), float(gain_theta)
        self.setpoint_r = setpoint_r_mm / 1e3
        self.setpoint_theta = math.radians(setpoint_theta_deg)
        self.step = step_mm / 1e3

    def act(self, r: float, theta: float) -> Action:
        return Action(dr=self.gain_r * (self.setpoint_r - r),
                      dtheta=self.gain_theta * (self.setpoint_theta - theta),
                      de=self.step)
