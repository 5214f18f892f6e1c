"""What a warm start carries into the navigator beyond the two encoders: the CMA projections
(recipe "with-projections"), and which parameters a frozen encoder keeps still.

The pre-trained alignment scores token l against path step j through two projections into
the cross-modal space, A_lj = (P_x x_l + b_x) . (P_v h_j + b_v) (altr.models.two_tower; the
cosine option normalises both sides, the bilinear form is the same up to the norms). The
navigator's text attention scores token l against its state h_t by
(W_q h_t + b_q) . x_l / sqrt(E). Its query map is therefore given the alignment's own
bilinear form, the only terms that vary over tokens:

    W_q = sqrt(E) P_x^T P_v,    b_q = sqrt(E) P_x^T b_v

(sqrt(E) cancels the attention's scaling; the cosine option's norms and temperature are left
out). Shapes always allow it: W_q maps the visual state (hidden) to the text space (out_dim),
and P_x^T P_v does too. The navigator's visual query maps the text context to a view; no
pre-trained layer relates text to views (CMA relates text to visual states, NVS states to
views), so it starts from random weights.
"""

from __future__ import annotations

import math
from pathlib import Path

import torch
from torch import nn

from altr.agents.navigator import Navigator

PROJECTION_KEYS = ("text_proj.weight", "text_proj.bias", "visual_proj.weight", "visual_proj.bias")


def cma_text_query(pretrained: str | Path, text_dim: int, hidden: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(W_q, b_q) of the navigator's text query from the CMA projections of the pre-training
    run `pretrained` (its checkpoint.pt); errors name the run when it has none."""
    from altr.pretrain.checkpoint import read_checkpoint

    root = Path(pretrained)
    if root.name == "encoders" and not (root / "checkpoint.pt").exists():
        root = root.parent  # the run's encoders/ folder: its checkpoint sits beside it
    try:
        state = read_checkpoint(root)
    except FileNotFoundError:
        raise FileNotFoundError(f"{pretrained}: warm_projections needs the pre-training run directory "
                                "(its checkpoint.pt holds the CMA projections), not only its encoders") from None
    if "cma" not in state["config"]["tasks"]:
        raise ValueError(f"{pretrained}: trained {state['config']['tasks']}, without CMA: it has no "
                         "trained cross-modal projections for warm_projections")
    model = state["model"]
    missing = [k for k in PROJECTION_KEYS if k not in model]
    if missing:
        raise ValueError(f"{pretrained}: checkpoint lacks {missing}")
    p_x, p_v, b_v = model["text_proj.weight"], model["visual_proj.weight"], model["visual_proj.bias"]
    if p_x.shape[1] != text_dim or p_v.shape[1] != hidden:
        raise ValueError(f"{pretrained}: projections read text {p_x.shape[1]}-d and states {p_v.shape[1]}-d, "
                         f"the navigator's encoders give {text_dim} and {hidden}")
    scale = math.sqrt(text_dim)
    return scale * p_x.T @ p_v, scale * p_x.T @ b_v


def load_projections(model: Navigator, pretrained: str | Path) -> None:
    """Set the navigator's text query to the pre-trained alignment's bilinear form."""
    weight, bias = cma_text_query(pretrained, model.cfg.language.out_dim, model.cfg.visual.hidden)
    with torch.no_grad():
        model.text_query.weight.copy_(weight)
        model.text_query.bias.copy_(bias)


def encoder_parameters(model: Navigator) -> list[nn.Parameter]:
    """The parameters `frozen_encoder_steps` holds still: both encoders, word embeddings included."""
    return list(model.language.parameters()) + list(model.visual.parameters())
