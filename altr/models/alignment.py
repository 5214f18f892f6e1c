"""The cross-modal alignment score of the paper (Eqs. 7-9), as pure functions of tensors.

    A      = H^X (H^V)^T                      (Eq. 7)  [n tokens, m steps]
    c_l    = softmax(A_l) . A_l               (Eq. 8)  one value per token l
    score  = softmin(c) . c                   (Eq. 9)  one value per pair

Eq. 8 is a content-based pooling over the path steps of each token's row; Eq. 9 is a soft
minimum over the tokens, so a pair scores high only when every token finds some step it aligns
with ("best worst-case alignment"). Padding is handled by masks: padded steps take no
softmax mass in Eq. 8 and padded tokens take no softmin mass in Eq. 9, so the score of a pair
does not depend on how much padding its batch needed.
"""

from __future__ import annotations

import torch
from torch import Tensor


def _check_masks(n_valid: Tensor, what: str) -> None:
    if bool((n_valid == 0).any()):
        rows = torch.nonzero(n_valid == 0).flatten().tolist()
        raise ValueError(f"alignment score: pair(s) {rows[:10]} have no valid {what}")


def alignment_matrix(text_states: Tensor, visual_states: Tensor) -> Tensor:
    """Eq. 7 for a batch: (P, n, d) x (P, m, d) -> (P, n, m). Both sides must already live in
    the same space (the model projects them to a common size first)."""
    if text_states.dim() != 3 or visual_states.dim() != 3:
        raise ValueError(
            f"alignment_matrix expects (P, n, d) and (P, m, d); got {tuple(text_states.shape)} "
            f"and {tuple(visual_states.shape)}"
        )
    if text_states.shape[0] != visual_states.shape[0] or text_states.shape[2] != visual_states.shape[2]:
        raise ValueError(
            f"alignment_matrix: batch or feature sizes differ: {tuple(text_states.shape)} vs "
            f"{tuple(visual_states.shape)}"
        )
    return torch.bmm(text_states, visual_states.transpose(1, 2))


def token_summaries(A: Tensor, step_mask: Tensor) -> Tensor:
    """Eq. 8: c_l = sum_j softmax_j(A_lj) A_lj over the valid steps j. (P, n, m) -> (P, n)."""
    if step_mask.shape != (A.shape[0], A.shape[2]):
        raise ValueError(f"step_mask has shape {tuple(step_mask.shape)}, expected {(A.shape[0], A.shape[2])}")
    _check_masks(step_mask.sum(1), "path steps")
    mask = step_mask[:, None, :]
    logits = A.masked_fill(~mask, float("-inf"))
    weights = torch.softmax(logits, dim=2)
    return (weights * A.masked_fill(~mask, 0.0)).sum(2)


def soft_min_pool(c: Tensor, token_mask: Tensor) -> Tensor:
    """Eq. 9: score = sum_l softmin_l(c) c_l over the valid tokens l. (P, n) -> (P,)."""
    if token_mask.shape != c.shape:
        raise ValueError(f"token_mask has shape {tuple(token_mask.shape)}, expected {tuple(c.shape)}")
    _check_masks(token_mask.sum(1), "tokens")
    weights = torch.softmax((-c).masked_fill(~token_mask, float("-inf")), dim=1)
    return (weights * c.masked_fill(~token_mask, 0.0)).sum(1)


def cma_score(A: Tensor, token_mask: Tensor, step_mask: Tensor) -> Tensor:
    """Eqs. 8-9 on an alignment matrix A (P, n, m) with boolean masks token_mask (P, n) and
    step_mask (P, m) (True = real entry). Returns one score per pair, shape (P,)."""
    if A.dim() != 3:
        raise ValueError(f"cma_score expects A of shape (P, n, m), got {tuple(A.shape)}")
    return soft_min_pool(token_summaries(A, step_mask.bool()), token_mask.bool())
