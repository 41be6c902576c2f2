"""EdgeFollow over randomised objects, motions, starts and depths, observed through the perceived edge pose.

The training env of ``policy=learned`` (``touchlab train-policy``): every episode draws one of the
:class:`~touchlab.envs.edge_follow.EdgeFollowEnv` instances (one per object × motion), a contact depth
offset (the paper's Δ) and a seed for the start along the contour and the start offset; each contact is
observed as :func:`~touchlab.policy.learned.edge_features` of the oracle perception's (r, θ) (the exact
contour) plus Gaussian noise of a trained CNN's size, so the policy learns to act on an edge estimate,
whichever perception plugin gives it in ``touchlab follow``. Actions, rewards and stops are the
EdgeFollow env's.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from touchlab.envs.edge_follow import EdgeFollowEnv
from touchlab.errors import TouchlabError
from touchlab.perception.oracle import edge_truth
from touchlab.policy.learned import FEATURE_CLIP, FEATURES, edge_features, reading

MM = 1e-3


class RandomisedEdgeFollowEnv(gym.Env):
    """EdgeFollow on an (object, motion) drawn per episode, at a drawn depth offset, observed as edge features.

    * Observation: :func:`~touchlab.policy.learned.edge_features` (``float32[6]``) of the true (r, θ) plus
      N(0, ``noise_r_mm``), N(0, ``noise_theta_deg``), scaled by the env's ``max_dr_mm`` and ``max_dtheta_deg``.
    * Action, reward, termination: ``touchlab/EdgeFollow-v0``'s, the reward less ``angle_penalty`` × |θ| /
      ``max_dtheta_deg`` (the env rewards progress and penalises |r| only: without it a policy may travel
      faster by holding the sensor turned and moving along its axis); ``info`` adds ``object``, ``motion``
      and ``depth_offset_mm``.
    """

    metadata = {"render_modes": []}

    def __init__(self, objects: Sequence[str] = ("disk",), motions: Sequence[str] = ("tap",),
                 overrides: Sequence[str] = (), depth_offset_mm: Sequence[float] = (0.0, 0.0),
                 noise_r_mm: float = 0.0, noise_theta_deg: float = 0.0, angle_penalty: float = 0.0) -> None:
        """``objects``, ``motions``: options of those groups; ``overrides``: of ``conf/env.yaml`` for every
        env (``random_start=true``, ``r_init_jitter_mm=10``); ``depth_offset_mm``: [lo, hi] of the uniform draw;
        ``angle_penalty``: minus this × |true θ| / ``max_dtheta_deg`` at every contact still on the edge."""
        if not objects or not motions:
            raise TouchlabError(f"objects={list(objects)}, motions={list(motions)}: name at least one of each")
        lo, hi = (float(v) for v in depth_offset_mm)
        if lo > hi:
            raise TouchlabError(f"depth_offset_mm=[{lo:g}, {hi:g}]: give [min, max] with min <= max")
        for key, value in {"noise_r_mm": noise_r_mm, "noise_theta_deg": noise_theta_deg,
                           "angle_penalty": angle_penalty}.items():
            if not math.isfinite(value) or value < 0:
                raise TouchlabError(f"{key}={value!r} must be 0 or more")
        self.depth_range = (lo * MM, hi * MM)
        self.noise = (float(noise_r_mm) * MM, math.radians(float(noise_theta_deg)))
        self.angle_penalty = float(angle_penalty)
        self.envs: list[EdgeFollowEnv] = []
        self.names: list[tuple[str, str]] = []
        try:
            for obj in objects:
                for motion in motions:
                    self.envs.append(EdgeFollowEnv([f"object={obj}", f"motion={motion}", *overrides]))
                    self.names.append((str(obj), str(motion)))
        except BaseException:
            self.close()
            raise
        self.depths = [env.motion.contact_depth for env in self.envs]
        first = self.envs[0]
        self.scale = (first.max_dr, first.max_dtheta)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Box(-FEATURE_CLIP, FEATURE_CLIP, shape=(FEATURES,), dtype=np.float32)
        self.current = first
        self.previous: tuple[float, float] | None = None
        self.last_action = np.zeros(2, dtype=np.float32)
        self.episode_info: dict[str, Any] = {}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Draw the (object, motion) and the depth offset, then reset that env with a seed drawn from this one's."""
        super().reset(seed=seed)
        rng = self.np_random
        k = int(rng.integers(len(self.envs)))
        self.current = self.envs[k]
        offset = float(rng.uniform(*self.depth_range))
        if self.depths[k] is not None:
            self.current.motion.set_contact_depth(self.depths[k] + offset)
        else:
            offset = 0.0
        _, info = self.current.reset(seed=int(rng.integers(2**31 - 1)), options=options)
        self.previous, self.last_action = None, np.zeros(2, dtype=np.float32)
        self.episode_info = {"object": self.names[k][0], "motion": self.names[k][1], "depth_offset_mm": offset / MM}
        return self._observe(), {**info, **self.episode_info}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        _, reward, terminated, truncated, info = self.current.step(action)
        if self.angle_penalty and math.isfinite(info["true_theta_deg"]):
            reward -= self.angle_penalty * abs(info["true_theta_deg"]) / math.degrees(self.scale[1])
        self.last_action = np.clip(np.asarray(action, dtype=np.float32).reshape(2), -1.0, 1.0)
        return self._observe(), reward, terminated, truncated, {**info, **self.episode_info}

    def close(self) -> None:
        """Close every env (their rigs); safe to call twice."""
        for env in self.envs:
            env.close()

    def _observe(self) -> np.ndarray:
        """Edge features of the current contact: the oracle's (r, θ) plus the perception noise."""
        truth = edge_truth(self.current.contour, self.current.pose)[1]
        rng = self.np_random
        r = truth.r + float(rng.normal(0.0, self.noise[0])) if self.noise[0] > 0 else truth.r
        theta = truth.theta + float(rng.normal(0.0, self.noise[1])) if self.noise[1] > 0 else truth.theta
        estimate = reading(r, theta)
        features = edge_features(*estimate, self.previous, self.last_action, *self.scale)
        self.previous = estimate
        return features
