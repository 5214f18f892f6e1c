"""The learning rules of the two agents as pure functions over a rollout record's tensors
((B, T) per step, `mask` true where the agent acted); tested on hand-made rollouts."""

from __future__ import annotations

import torch
from torch import Tensor


def masked_mean(values: Tensor, mask: Tensor) -> Tensor:
    mask = mask.to(values.dtype)
    return (values * mask).sum() / mask.sum().clamp(min=1.0)


def imitation_loss(logits: Tensor, targets: Tensor, mask: Tensor) -> Tensor:
    """Cross-entropy of (B, T, A) logits against (B, T) target columns, averaged over the
    acting steps: behaviour cloning (teacher forcing) and student forcing alike; they differ
    only in which states the rollout visited."""
    log_probs = torch.log_softmax(logits, dim=-1)
    picked = torch.gather(log_probs, -1, targets.clamp(min=0)[..., None]).squeeze(-1)
    return -masked_mean(picked, mask)


def discounted_returns(rewards: Tensor, mask: Tensor, gamma: float) -> Tensor:
    """R_t = sum_{i >= t} gamma^(i - t) r_i over each row's acting steps (zeros elsewhere)."""
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must lie in [0, 1], got {gamma}")
    r = rewards * mask.to(rewards.dtype)
    out = torch.zeros_like(r)
    running = torch.zeros_like(r[:, 0])
    for t in range(r.shape[1] - 1, -1, -1):
        running = r[:, t] + gamma * running
        out[:, t] = running
    return out * mask.to(rewards.dtype)


def reinforce_losses(log_probs: Tensor, entropy: Tensor, values: Tensor, returns: Tensor,
                     mask: Tensor, *, standardise: bool = False) -> dict[str, Tensor]:
    """REINFORCE with a learned baseline: policy loss -E[log pi(a_t|s_t) (R_t - b_t)] (the
    advantage is a constant for the policy), value loss E[(b_t - R_t)^2], and the mean entropy
    (the caller weighs it as a bonus). `standardise`: the advantage divided by its standard
    deviation over the acting steps (not re-centred: its sign, better or worse than the
    baseline expects, is kept), so the policy term does not scale with the reward's unit."""
    advantage = (returns - values).detach()
    if standardise:
        acting = advantage[mask.bool()]
        if acting.numel() > 1:
            advantage = advantage / acting.std().clamp(min=1e-6)
    return {"policy": -masked_mean(log_probs * advantage, mask),
            "value": masked_mean((values - returns.detach()) ** 2, mask),
            "entropy": masked_mean(entropy, mask)}
