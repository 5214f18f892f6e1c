"""Seeded parameter initialisation from a caller-owned torch.Generator, so that building a
model never touches (or reseeds) torch's global RNG. The distributions are PyTorch's defaults
for each layer type."""

from __future__ import annotations

import math

import torch
from torch import nn


def preserve_global_rng():
    """Context in which layer constructors may run their default (global-RNG) initialisation
    without changing torch's global RNG state as the caller sees it; `init_module` then draws
    the real values from the caller's generator."""
    return torch.random.fork_rng(devices=[])


@torch.no_grad()
def init_module(module: nn.Module, generator: torch.Generator) -> None:
    """Re-initialise every Linear, LSTM, LSTMCell and Embedding inside `module` (PyTorch's
    default distributions, drawn from `generator`), in a fixed module order."""
    for sub in module.modules():
        if isinstance(sub, nn.Linear):
            bound = 1.0 / math.sqrt(sub.in_features) if sub.in_features > 0 else 0.0
            nn.init.uniform_(sub.weight, -bound, bound, generator=generator)
            if sub.bias is not None:
                nn.init.uniform_(sub.bias, -bound, bound, generator=generator)
        elif isinstance(sub, (nn.LSTM, nn.LSTMCell)):
            bound = 1.0 / math.sqrt(sub.hidden_size)
            for _, param in sorted(sub.named_parameters(recurse=False)):
                nn.init.uniform_(param, -bound, bound, generator=generator)
        elif isinstance(sub, nn.Embedding):
            nn.init.normal_(sub.weight, 0.0, 1.0, generator=generator)
            if sub.padding_idx is not None:
                sub.weight[sub.padding_idx].zero_()
