"""``policy=learned``: a trained network maps the perceived edge pose to the next move (``touchlab train-policy``).

The network sees :func:`edge_features` of each contact: the perceived (r − r0, θ), their change since the
last contact and the last action, scaled by the largest move of one action. It answers a normalised
(Δr, Δθ) in [-1, 1]², which :class:`LearnedPolicy` turns into the next contact exactly as
``touchlab/EdgeFollow-v0`` does (turn by Δθ, then Δr along the sensor's new axis and ``step_mm``
across it: :func:`touchlab.envs.plan_in_sensor_frame`). So the policy trained in the env acts the same
in ``touchlab follow``, ``reproduce`` and the env, on any perception plugin's estimate.

The file is a plain dict (tensors, numbers, strings) written with ``torch.save`` and read with
``torch.load(weights_only=True)``: :data:`FORMAT`, the hidden widths, the action scales and the
network's ``state_dict``; never a pickle.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from touchlab.errors import TouchlabError
from touchlab.files import local_file
from touchlab.model.model_file import NotPlainFile, load_plain
from touchlab.perception.base import EdgeEstimate
from touchlab.policy.base import Action, Decision, Observation, Policy, check_step_mm
from touchlab.policy.servo import plan
from touchlab.pose import Pose, wrap_angle

MM = 1e-3
FORMAT = "touchlab-learned-policy-1"
FEATURES = 6  # r, θ, their change since the last contact, the last action (Δr, Δθ)
FEATURE_CLIP = 4.0  # features are clipped to ±this (a far-off reading saturates instead of extrapolating)


def edge_features(r: float, theta: float, previous: tuple[float, float] | None, last_action: Sequence[float],
                  scale_r: float, scale_theta: float) -> np.ndarray:
    """The network's input at one contact: (r, θ) relative to the set-point, their change since ``previous``
    (zero at the first contact) in units of ``scale_r`` (m) and ``scale_theta`` (rad), and the last
    normalised action; an unreadable (NaN) estimate reads as on the edge."""
    r, theta = reading(r, theta)
    dr, dtheta = (0.0, 0.0) if previous is None else (r - previous[0], wrap_angle(theta - previous[1]))
    values = [r / scale_r, theta / scale_theta, dr / scale_r, dtheta / scale_theta, *last_action]
    return np.clip(np.asarray(values, dtype=np.float32), -FEATURE_CLIP, FEATURE_CLIP)


def reading(r: float, theta: float) -> tuple[float, float]:
    """(r, θ) with θ wrapped to (-π, π]; an unreadable (NaN) estimate reads as on the edge, (0, 0)."""
    return (float(r), wrap_angle(float(theta))) if math.isfinite(r) and math.isfinite(theta) else (0.0, 0.0)


class PolicyNetwork(nn.Module):
    """An MLP (tanh hidden layers) from :func:`edge_features` to the mean normalised action: PPO's actor."""

    def __init__(self, hidden: Sequence[int] = (64, 64)) -> None:
        super().__init__()
        widths = [FEATURES, *[int(h) for h in hidden]]
        layers: list[nn.Module] = []
        for a, b in zip(widths[:-1], widths[1:]):
            layers += [nn.Linear(a, b), nn.Tanh()]
        layers.append(nn.Linear(widths[-1], 2))
        self.layers = nn.Sequential(*layers)
        self.hidden = tuple(int(h) for h in hidden)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.layers(features)

    def act(self, features: np.ndarray) -> np.ndarray:
        """The normalised action for one feature vector, clipped to [-1, 1] as the env's action space holds it."""
        with torch.no_grad():
            out = self(torch.as_tensor(features, dtype=torch.float32)[None])[0].numpy()
        return np.clip(out, -1.0, 1.0)


def save_policy(path: Path, network: PolicyNetwork, max_dr: float, max_dtheta: float,
                info: dict[str, Any] | None = None) -> Path:
    """Write ``network`` and its action scales (m, rad) as a plain dict for :func:`load_policy`;
    ``info``: numbers and strings recorded beside it (how it was trained)."""
    from touchlab.files import atomic_open

    payload = {"format": FORMAT, "hidden": list(network.hidden), "max_dr_mm": max_dr / MM,
               "max_dtheta_deg": math.degrees(max_dtheta), "state_dict": network.state_dict(), "info": dict(info or {})}
    with atomic_open(path, "wb") as fh:
        torch.save(payload, fh)
    return Path(path)


def load_policy(location: str | Path) -> tuple[PolicyNetwork, float, float, dict[str, Any]]:
    """The network, its action scales (Δr in m, Δθ in rad) and training info of a :func:`save_policy` file
    (a path or an MLflow ``runs:/RUN_ID/policy.pt`` URI), read with ``weights_only=True``."""
    path = _local_path(str(location))
    try:
        payload = load_plain(path)
    except NotPlainFile as exc:
        raise TouchlabError(f"policy.model_path={location}: {exc.reason}, so it is not a learned policy; give the "
                            "policy.pt that `touchlab train-policy` wrote") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise TouchlabError(f"policy.model_path={location} is a torch file but not a learned policy ({FORMAT}); "
                            "give the policy.pt that `touchlab train-policy` wrote")
    network = PolicyNetwork(payload["hidden"])
    network.load_state_dict(payload["state_dict"])
    network.eval()
    return (network, float(payload["max_dr_mm"]) * MM, math.radians(float(payload["max_dtheta_deg"])),
            dict(payload.get("info", {})))


def _local_path(location: str) -> Path:
    return local_file(location, "policy.model_path", "give the policy.pt a `touchlab train-policy` run wrote "
                      "(printed at its end) or runs:/RUN_ID/policy.pt", ("runs:/", "mlflow-artifacts:/"))


class LearnedPolicy(Policy):
    """The trained network on each contact's perceived (r − r0, θ): turn by Δθ, move Δr along the new axis
    and ``step_mm`` across it (as in ``touchlab/EdgeFollow-v0``)."""

    def __init__(self, model_path: str | None = None, setpoint_r_mm: float = 0.0, step_mm: float = 3.0,
                 name: str = "learned") -> None:
        if model_path is None:
            raise TouchlabError(f"policy {name}: policy.model_path=null; give the policy.pt a `touchlab train-policy` "
                                "run wrote (policy.model_path=PATH or runs:/RUN_ID/policy.pt)")
        check_step_mm(name, step_mm)
        self.name = name
        self.network, self.max_dr, self.max_dtheta, self.info = load_policy(model_path)
        self._setpoint_r = float(setpoint_r_mm) * MM
        self.step = float(step_mm) * MM
        self.reset()

    @property
    def nominal_step(self) -> float:
        return self.step

    @property
    def setpoint_r(self) -> float:
        return self._setpoint_r

    def reset(self) -> None:
        self.previous: tuple[float, float] | None = None
        self.last_action = np.zeros(2, dtype=np.float32)

    def normalised_action(self, r: float, theta: float) -> np.ndarray:
        """The network's action in [-1, 1]² for the perceived (r, θ) (m, rad), remembering them for the next."""
        relative = reading(r - self.setpoint_r, theta)
        action = self.network.act(edge_features(*relative, self.previous, self.last_action, self.max_dr,
                                                self.max_dtheta))
        self.previous, self.last_action = relative, action.astype(np.float32)
        return action

    def decide(self, observation: Observation) -> Decision:
        """The next contact from where the sensor was, at the tilt the contact was aimed at; the move is
        recorded in the predicted edge frame (as the servo's is)."""
        if observation.pose is None:
            raise TouchlabError(f"policy {self.name}: deciding needs the contact's pose (Observation.pose)")
        a = self.normalised_action(observation.r, observation.theta)
        move = Action(dr=float(a[0]) * self.max_dr, dtheta=float(a[1]) * self.max_dtheta, de=self.step)
        aimed = observation.target or observation.pose
        target = sensor_frame_target(observation.pose, move).moved(roll=aimed.roll, pitch=aimed.pitch)
        theta = observation.theta if math.isfinite(observation.theta) else 0.0
        gap = move.dtheta + theta  # from the predicted edge frame to the turned sensor's
        recorded = Action(dr=move.dr * math.cos(gap) - move.de * math.sin(gap), dtheta=move.dtheta,
                          de=move.dr * math.sin(gap) + move.de * math.cos(gap))
        return Decision(target, recorded)


def sensor_frame_target(pose: Pose, move: Action) -> Pose:
    """Turn by Δθ, then Δr along the turned axis and Δe across it: the env's
    :func:`touchlab.envs.plan_in_sensor_frame` (Eq. 1's plan with the estimate r = 0, θ = −Δθ)."""
    return plan(pose, EdgeEstimate(0.0, -move.dtheta), move)
