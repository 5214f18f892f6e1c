"""One batch of episodes through the navigator and the environment, as a record of tensors.

Modes: "teacher" follows the teacher's actions (behaviour cloning), "sample" draws each
action from the policy with a caller-owned torch.Generator (student forcing, policy
gradient), "greedy" takes the most probable action (evaluation; with `stop_on_revisit`, a
move back onto a viewpoint already stood on becomes STOP). In every mode the record
holds the logits, the chosen and the teacher actions (columns: 0 = STOP, k + 1 = candidate
k), log-probabilities, entropies, values and the acting mask, each (B, T)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from altr.agents.env import STOP, Episode, PanoramicEnv
from altr.agents.navigator import Navigator, move_inputs, start_moves

MODES = ("teacher", "sample", "greedy")


@dataclass
class Rollout:
    logits: Tensor  # (B, T, A) A = 1 + widest candidate list over the episode (-inf padded)
    actions: Tensor  # (B, T) int64 columns taken
    teacher: Tensor | None  # (B, T) int64 teacher columns (None without goals)
    log_probs: Tensor  # (B, T) of the taken actions
    entropy: Tensor  # (B, T)
    values: Tensor  # (B, T)
    mask: Tensor  # (B, T) bool: the agent acted at t
    env_s: float  # seconds spent in the environment


def rollout(model: Navigator, env: PanoramicEnv, episodes: Sequence[Episode], tokens: Tensor, lengths: Tensor,
            mode: str, *, generator: torch.Generator | None = None, stop_on_revisit: bool = False) -> Rollout:
    import time

    if mode not in MODES:
        raise ValueError(f"rollout mode must be one of {MODES}, got {mode!r}")
    if mode == "sample" and generator is None:
        raise ValueError("sampling needs a torch.Generator (seeded by the caller)")
    device = tokens.device
    t0 = time.perf_counter()
    obs = env.reset(episodes)
    env_s = time.perf_counter() - t0
    if mode == "teacher" and obs.teacher is None:
        raise ValueError("teacher forcing needs goals")
    text, text_mask = model.encode_instructions(tokens, lengths)
    state = model.initial_state(len(episodes), device)
    previous_move = torch.as_tensor(start_moves(len(episodes)), device=device)
    updates_first = model.cfg.updates_first
    steps: list[dict[str, Any]] = []
    while not env.done:
        as_t = lambda a, dt=torch.float32: torch.as_tensor(a, device=device, dtype=dt)  # noqa: E731
        out = model.act(text, text_mask, state, as_t(obs.features), as_t(obs.orientations),
                        as_t(obs.candidate_view, torch.int64), as_t(obs.candidate_orientation),
                        as_t(obs.candidate_mask, torch.bool), previous_move if updates_first else None)
        active = torch.as_tensor(obs.active, device=device)
        keep = active[:, None]
        if out.state is not None:  # h_t already holds step t (the navigator updates first)
            state = [(torch.where(keep, h1, h0), torch.where(keep, c1, c0))
                     for (h1, c1), (h0, c0) in zip(out.state, state, strict=True)]
        log_p = torch.log_softmax(out.logits, dim=-1)
        probs = log_p.exp()
        entropy = -(probs * log_p.masked_fill(probs == 0, 0.0)).sum(-1)
        teacher_cols = None if obs.teacher is None else torch.as_tensor(obs.teacher + 1, device=device)
        if mode == "teacher":
            assert teacher_cols is not None
            cols = teacher_cols
        elif mode == "greedy":
            cols = out.logits.argmax(-1)
            if stop_on_revisit and obs.candidate_mask.shape[1]:
                visited = torch.as_tensor(env.candidate_visited(), device=device)
                back = (cols > 0) & visited.gather(1, (cols - 1).clamp(min=0)[:, None]).squeeze(1)
                cols = torch.where(back, torch.zeros_like(cols), cols)
        else:
            cols = torch.multinomial(probs.detach().cpu(), 1, generator=generator).squeeze(-1).to(device)
        cols = torch.where(active, cols, torch.zeros_like(cols))
        actions = cols.cpu().numpy() - 1  # column 0 = STOP = -1
        steps.append({"logits": out.logits, "actions": cols, "teacher": teacher_cols, "entropy": entropy,
                      "log_probs": log_p.gather(1, cols[:, None]).squeeze(1), "values": out.value,
                      "mask": active})
        move = torch.as_tensor(move_inputs(actions, obs.candidate_orientation), device=device)
        if updates_first:
            previous_move = move
        else:
            new_state = model.advance(out.pooled, move, state)
            state = [(torch.where(keep, h1, h0), torch.where(keep, c1, c0))
                     for (h1, c1), (h0, c0) in zip(new_state, state, strict=True)]
        t0 = time.perf_counter()
        obs = env.step(np.where(obs.active, actions, STOP))
        env_s += time.perf_counter() - t0
    width = max(s["logits"].shape[1] for s in steps)
    logits = torch.stack([torch.nn.functional.pad(s["logits"], (0, width - s["logits"].shape[1]),
                                                  value=float("-inf")) for s in steps], 1)
    stack = lambda key: torch.stack([s[key] for s in steps], 1)  # noqa: E731
    teacher = None if steps[0]["teacher"] is None else stack("teacher")
    return Rollout(logits=logits, actions=stack("actions"), teacher=teacher, log_probs=stack("log_probs"),
                   entropy=stack("entropy"), values=stack("values"), mask=stack("mask"), env_s=env_s)
