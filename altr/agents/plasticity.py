"""Warm starts that keep the encoders' plasticity. Pre-training (Adam at 3e-3, no weight
decay) hands over encoders 2.5-3.8x the norm of a fresh init with many saturated gates; Adam
then moves every tensor by about the same absolute amount as it moves a fresh one, so relative
to its size a warm tensor moves a third as far. Three controls, each a warm-start recipe
(AgentConfig.warm_recipe; all train every parameter at the cold rate, as `same-lr`):

- `shrink-perturb` (Ash & Adams, "On Warm-Starting Neural Network Training", NeurIPS 2020):
  theta_0 = shrink_lambda * theta_pretrained + perturb_sigma * theta_fresh;
- `norm-matched`: each pre-trained tensor rescaled to the norm of the fresh init of that
  tensor, its direction kept;
- `relative-lr`: the pre-trained tensors as they are, each with its own rate, the cold rate
  times ||theta_pretrained|| / ||theta_fresh||, so one Adam step moves it the same fraction of
  its size as it moves the cold agent's tensor.

theta_fresh is what the cold agent of the same seed starts from: the navigator built with the
warm encoders' sizes from the run's seed, its word embedding the GloVe rows of the warm
vocabulary (as a cold agent's is). Every parameter of each warm-started encoder is treated,
the word embedding included; the feature normalisation (buffers) stays the pre-training's.
"""

from __future__ import annotations

from collections.abc import Iterator

import torch
from torch import nn

WARM_INITS = ("as-pretrained", "shrink-perturb", "norm-matched")


def warm_parameters(model: nn.Module, language: bool, visual: bool) -> Iterator[tuple[str, nn.Parameter]]:
    """(name, parameter) of the warm-started encoders, in model order."""
    for name, param in model.named_parameters():
        if (language and name.startswith("language.")) or (visual and name.startswith("visual.")):
            yield name, param


def _fresh_of(fresh: nn.Module) -> dict[str, torch.Tensor]:
    return dict(fresh.named_parameters())


@torch.no_grad()
def apply_warm_init(model: nn.Module, fresh: nn.Module, kind: str, *, language: bool, visual: bool,
                    shrink_lambda: float = 1.0, perturb_sigma: float = 0.0) -> dict[str, float]:
    """Transform the warm tensors of `model` in place (`kind` of WARM_INITS); returns each
    tensor's norm over its fresh init's norm after the transform."""
    if kind not in WARM_INITS:
        raise ValueError(f"warm_init must be one of {WARM_INITS}, got {kind!r}")
    reference = _fresh_of(fresh)
    ratios = {}
    for name, param in warm_parameters(model, language, visual):
        init = reference.get(name)
        if init is None or init.shape != param.shape:
            raise ValueError(f"warm init: the fresh navigator has no tensor {name} of shape {tuple(param.shape)}")
        if kind == "shrink-perturb":
            param.copy_(shrink_lambda * param + perturb_sigma * init)
        elif kind == "norm-matched" and float(param.norm()) > 0:
            param.mul_(init.norm() / param.norm())
        ratios[name] = float(param.norm() / init.norm()) if float(init.norm()) > 0 else 1.0
    return ratios


@torch.no_grad()
def relative_rates(model: nn.Module, fresh: nn.Module, *, language: bool, visual: bool) -> dict[str, float]:
    """Each warm tensor's norm over its fresh init's (1 where the fresh tensor is zero): the
    factor `relative-lr` multiplies its rate by."""
    reference = _fresh_of(fresh)
    out = {}
    for name, param in warm_parameters(model, language, visual):
        init_norm = float(reference[name].norm())
        out[name] = float(param.norm()) / init_norm if init_norm > 0 else 1.0
    return out
