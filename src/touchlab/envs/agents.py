"""Reference agents for ``touchlab/EdgeFollow-v0``: the paper's servo (Eq. 1) on the true edge pose.

A baseline a learned policy has to match, and the check that the environment's action means what
the follow loop's does: run in the env, it follows the contour exactly as ``touchlab follow
perception=oracle`` does.
"""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from touchlab.config import compose
from touchlab.envs.edge_follow import EdgeFollowEnv
from touchlab.perception.oracle import OraclePerception
from touchlab.plugins import build_kind
from touchlab.policy.servo import ServoPolicy


class OracleServoAgent:
    """Maps the true (r, θ) at the env's current contact through a policy to the env's action.

    The truth is :class:`~touchlab.perception.oracle.OraclePerception`'s (the nearest point of the exact
    contour), the policy by default ``conf/policy/servo.yaml`` (unit gains, set-point 0); its
    tangential step is the env's ``step_mm``, not the policy's.
    """

    def __init__(self, env: gym.Env, policy: ServoPolicy | None = None) -> None:
        self.env: EdgeFollowEnv = env.unwrapped
        self.policy = policy or build_kind("policy", compose("follow").policy)
        self.perception = OraclePerception(self.env.contour)

    def __call__(self, observation: Any = None) -> np.ndarray:
        """The action for the env's current contact (``observation`` is not needed: the oracle reads the pose)."""
        estimate = self.perception(np.empty(0), self.env.pose)
        return self.env.action_for(self.policy.act(estimate.r, estimate.theta))
