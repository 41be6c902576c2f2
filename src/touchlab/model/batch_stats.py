"""Re-estimating a network's batch-norm statistics on unlabelled images of another domain (AdaBN).

A network trained on one sensor's images normalises each batch-norm layer's input by that sensor's
feature means and variances. Recomputing them on another sensor's images, with no label read and no
weight trained, is the cheapest domain adaptation there is (Li et al., "Revisiting batch normalization
for practical domain adaptation", 2016): the layers then see inputs distributed as in training.
"""
from __future__ import annotations

from collections.abc import Iterable

import torch
from torch import nn


def batch_norm_layers(network: nn.Module) -> list[nn.modules.batchnorm._BatchNorm]:
    """The network's batch-norm layers (any dimensionality), in module order."""
    return [m for m in network.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]


def reestimate_batch_norm(network: nn.Module, batches: Iterable[torch.Tensor]) -> list[dict[str, torch.Tensor]]:
    """Replace every batch-norm layer's running mean and variance by their average over ``batches``
    (network inputs); every other layer runs as in inference (dropout off) and no weight changes.

    Returns each layer's statistics before, as ``{"mean", "var"}``, so a caller can say how far the new
    images' features lie from the old ones'. A network without batch norm is left as it is."""
    layers = batch_norm_layers(network)
    before = [{"mean": layer.running_mean.clone(), "var": layer.running_var.clone()} for layer in layers]
    if not layers:
        return before
    momenta = [layer.momentum for layer in layers]
    network.eval()
    try:
        for layer in layers:
            layer.reset_running_stats()
            layer.momentum = None  # a cumulative average over the batches, not an exponential one
            layer.train()
        with torch.no_grad():
            for batch in batches:
                network(batch)
    finally:
        for layer, momentum in zip(layers, momenta):
            layer.momentum = momentum
        network.eval()
    return before


def statistics_change(layer: nn.modules.batchnorm._BatchNorm, before: dict[str, torch.Tensor]) -> dict[str, float]:
    """How far a layer's re-estimated statistics moved, averaged over its channels: ``mean_shift``, |new mean −
    old mean| in old standard deviations, and ``std_ratio``, the new standard deviation over the old."""
    old_std = torch.sqrt(before["var"] + layer.eps)
    new_std = torch.sqrt(layer.running_var + layer.eps)
    return {"mean_shift": float(((layer.running_mean - before["mean"]).abs() / old_std).mean()),
            "std_ratio": float((new_std / old_std).mean())}
