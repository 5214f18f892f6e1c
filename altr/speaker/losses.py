"""The speaker's training loss and sequence scores, pure functions of (B, n, V) word logits
and (B, n) target ids padded with <PAD>."""

from __future__ import annotations

import torch
from torch import Tensor


def token_log_probs(logits: Tensor, targets: Tensor, pad_id: int = 0) -> Tensor:
    """(B, n) log-probability of each target word, 0 at padding."""
    log_probs = torch.log_softmax(logits, dim=-1)
    real = targets != pad_id
    picked = torch.gather(log_probs, -1, targets.clamp(min=0)[..., None]).squeeze(-1)
    return torch.where(real, picked, torch.zeros_like(picked))


def sequence_log_probs(logits: Tensor, targets: Tensor, pad_id: int = 0) -> Tensor:
    """(B,) total log-probability of each target sequence."""
    return token_log_probs(logits, targets, pad_id).sum(1)


def teacher_forcing_loss(logits: Tensor, targets: Tensor, pad_id: int = 0) -> Tensor:
    """Cross-entropy per word, averaged over the real (non-padding) words of the batch."""
    real = (targets != pad_id).to(logits.dtype)
    return -(token_log_probs(logits, targets, pad_id) * real).sum() / real.sum().clamp(min=1.0)
