"""The paper's servo policy (Eq. 1): proportional control of (r, θ) plus a step along the tangent."""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.perception.base import EdgeEstimate
from touchlab.policy.base import Action, Decision, Observation, Policy, check_step_mm
from touchlab.pose import Pose, wrap_angle


def plan(pose: Pose, estimate: EdgeEstimate, action: Action) -> Pose:
    """The next contact pose (Eq. 1): Δr along the predicted normal, Δe along the predicted tangent, yaw + Δθ.

    The predicted outward normal points at φ = yaw − θ; the tangent (direction of travel) is the
    normal turned +90° (counter-clockwise), as for every ``Contour``.
    """
    phi = pose.yaw - estimate.theta
    normal = np.array([math.cos(phi), math.sin(phi)])
    tangent = np.array([-normal[1], normal[0]])
    x, y = pose.xy + action.dr * normal + action.de * tangent
    return Pose(float(x), float(y), pose.z, pose.roll, pose.pitch, wrap_angle(pose.yaw + action.dtheta))


class ServoPolicy(Policy):
    """Δr = g_r (r0 − r), Δθ = g_θ (θ0 − θ), then a step Δe along the predicted tangent."""

    def __init__(self, gain_r: float = 1.0, gain_theta: float = 1.0, setpoint_r_mm: float = 0.0,
                 setpoint_theta_deg: float = 0.0, step_mm: float = 3.0, name: str = "servo") -> None:
        for key, value in {"gain_r": gain_r, "gain_theta": gain_theta}.items():
            if not math.isfinite(value) or not 0 < value <= 2:
                raise TouchlabError(f"policy {name}: {key}={value!r} must be in (0, 2] (1 = the paper)")
        check_step_mm(name, step_mm)
        self.name = name
        self.gain_r, self.gain_theta = float(gain_r), float(gain_theta)
        self._setpoint_r = setpoint_r_mm / 1e3
        self.setpoint_theta = math.radians(setpoint_theta_deg)
        self.step = step_mm / 1e3

    @property
    def nominal_step(self) -> float:
        return self.step

    @property
    def setpoint_r(self) -> float:
        return self._setpoint_r

    def act(self, r: float, theta: float) -> Action:
        """Eq. 1 on a point estimate."""
        return Action(dr=self.gain_r * (self.setpoint_r - r),
                      dtheta=self.gain_theta * (self.setpoint_theta - theta),
                      de=self.step)

    def action_for(self, observation: Observation) -> Action:
        """The move in the predicted edge frame; the paper's servo reads the point estimate only."""
        return self.act(observation.r, observation.theta)

    def decide(self, observation: Observation) -> Decision:
        """:meth:`action_for` taken from where the sensor was (:func:`plan`), at the tilt the contact was
        aimed at (the measured tilt's drift is not fed back)."""
        if observation.pose is None:
            raise TouchlabError(f"policy {self.name}: deciding needs the contact's pose (Observation.pose)")
        action = self.action_for(observation)
        aimed = observation.target or observation.pose
        target = plan(observation.pose, observation.estimate, action).moved(roll=aimed.roll, pitch=aimed.pitch)
        return Decision(target, action)
