"""Losses of the auxiliary tasks as pure functions: the alignment loss of CMA (binary cross
entropy of the pair label), the InfoNCE coherence loss of NVS (Eq. 10) and their combination
alpha * L_alignment + (1 - alpha) * L_coherence."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def alignment_loss(logits: Tensor, labels: Tensor, pos_weight: float = 1.0) -> Tensor:
    """Mean binary cross entropy of pair logits (P,) against labels in {0, 1} (P,); positive
    pairs weigh `pos_weight` (1 = every pair counts once; the number of negatives per positive
    balances the classes, so predicting the prior is no longer a comfortable plateau)."""
    if logits.shape != labels.shape or logits.dim() != 1:
        raise ValueError(f"alignment_loss: logits {tuple(logits.shape)} and labels {tuple(labels.shape)} must both be (P,)")
    if logits.numel() == 0:
        raise ValueError("alignment_loss: empty batch")
    if not pos_weight > 0:
        raise ValueError(f"alignment_loss: pos_weight must be > 0, got {pos_weight}")
    weight = torch.as_tensor(pos_weight, dtype=logits.dtype, device=logits.device)
    return F.binary_cross_entropy_with_logits(logits, labels.to(logits.dtype), pos_weight=weight)


def info_nce(logits: Tensor, candidate_mask: Tensor, row_mask: Tensor | None = None) -> Tensor:
    """InfoNCE (Eq. 10) as the categorical cross entropy of picking candidate 0.

    logits (R, C): row r scores its C candidates; column 0 is the positive (the true future
    latent), columns 1.. are negatives. candidate_mask (R, C) bool: which candidates exist
    (missing negatives, e.g. a shorter negative path, get False); column 0 must be True on every
    used row. row_mask (R,) bool: rows that count (default all). Returns the mean over the
    counted rows of -log softmax(logits[r, mask])[0]."""
    if logits.dim() != 2 or candidate_mask.shape != logits.shape:
        raise ValueError(f"info_nce: logits {tuple(logits.shape)} and candidate_mask {tuple(candidate_mask.shape)} must be the same (R, C)")
    rows = torch.ones(logits.shape[0], dtype=torch.bool, device=logits.device) if row_mask is None else row_mask.bool()
    if rows.shape != (logits.shape[0],):
        raise ValueError(f"info_nce: row_mask has shape {tuple(rows.shape)}, expected ({logits.shape[0]},)")
    if not bool(rows.any()):
        raise ValueError("info_nce: no row to score")
    if not bool(candidate_mask[rows, 0].all()):
        raise ValueError("info_nce: the positive (column 0) is masked out on a counted row")
    masked = logits[rows].masked_fill(~candidate_mask[rows].bool(), float("-inf"))
    return -torch.log_softmax(masked, dim=1)[:, 0].mean()


def combined_loss(l_alignment: Tensor | None, l_coherence: Tensor | None, alpha: float = 0.5) -> Tensor:
    """alpha * L_alignment + (1 - alpha) * L_coherence (paper: alpha = 0.5). A task that is not
    trained passes None and the other loss is used with weight 1, so single-task runs optimise
    their own loss at full scale."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    if l_alignment is None and l_coherence is None:
        raise ValueError("combined_loss: no task loss given")
    if l_coherence is None:
        return l_alignment  # type: ignore[return-value]
    if l_alignment is None:
        return l_coherence
    return alpha * l_alignment + (1.0 - alpha) * l_coherence
