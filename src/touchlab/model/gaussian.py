"""The Gaussian head's loss: its negative log-likelihood on encoded targets, each target weighing the same.

A network with ``head: gaussian`` outputs, beside its encoded targets, one log-variance per target; it
is trained by ``torch.nn.GaussianNLLLoss``, so the variance it predicts for an image is its expected
squared error there. Several Gaussian predictions of one thing (the frames of a contact, the members
of an ensemble) combine as a mixture: the mean of the means, and the mean variance plus the spread of
the means (the law of total variance): :func:`touchlab.model.ensemble.mixture`.
"""
from __future__ import annotations

import torch
from torch import nn

from touchlab.task import Task

HEADS = ("mse", "gaussian")  # a CNN's output head: the paper's MSE point estimate, or a mean and a variance
#: Log-variance bounds on normalised targets (σ from 1e-3 to ~150 training standard deviations): exp stays finite.
LOG_VAR_MIN, LOG_VAR_MAX = -13.8, 10.0
GAUSSIAN_NLL = nn.GaussianNLLLoss(eps=1e-6, reduction="mean")


def variance(log_var: torch.Tensor) -> torch.Tensor:
    """The predicted variance (normalised units) from the network's log-variance outputs, kept finite."""
    return torch.exp(log_var.clamp(LOG_VAR_MIN, LOG_VAR_MAX))


def gaussian_nll(task: Task, means: torch.Tensor, log_var: torch.Tensor, encoded: torch.Tensor) -> torch.Tensor:
    """Gaussian NLL of the encoded targets ``encoded [N, outputs]`` under predicted ``means [N, outputs]`` and
    per-target ``log_var [N, targets]``, each target weighing the same.

    A wrapping angle (a (sin, cos) pair) counts as one target whose error is the chord between the two
    directions (≈ the angle's error in radians), so its variance is the angle's (rad²)."""
    if means.shape[1] == len(task.targets):
        return GAUSSIAN_NLL(means, encoded, variance(log_var))
    predicted, observed, i = [], [], 0
    for target in task.targets:
        if target.wrap:
            chord = torch.linalg.vector_norm(means[:, i:i + 2] - encoded[:, i:i + 2], dim=1)
            predicted.append(chord)
            observed.append(torch.zeros_like(chord))
            i += 2
        else:
            predicted.append(means[:, i])
            observed.append(encoded[:, i])
            i += 1
    return GAUSSIAN_NLL(torch.stack(predicted, 1), torch.stack(observed, 1), variance(log_var))
