"""The navigator of Sec. 5.1, built from the pre-training encoders.

At step t, with h_{t-1} the top layer of the visual encoder's LSTM (zeros at t = 0) and
a_{t-1} the move input of the previous action ([0, 0, 0, 1] at t = 0), in the step order of
Fried et al. (2018) and RCM (`updates_first`, the default):

    v_{t,1..36}  = VisualEncoder.views(features_t, orientations_t)     (views relative to the heading)
    h_t          = LSTM([pool(v_t; h_{t-1}); a_{t-1}], h_{t-1})         (the state sees where it stands)
    c_text       = Attention(h_t, h^X_{1..n})                           (Eq. 12)
    c_visual     = Attention(c_text, v_{t,1..36})                       (Eq. 13)
    p_d          = softmax_d([h_t; c_text; c_visual] W_c (u_d W_u)^T)   over STOP and the candidates

This is exactly the visual encoder's pre-training recurrence under move input "previous"
(altr.data.orientation.PathGeometry): at step t the pooled views of t and the move that led
to t, so a warm-started encoder sees the sequence it was trained on.

The ablation (`updates_first` false, move input "next") decides from h_{t-1}, which has not
seen the current panorama except through c_visual, and advances the LSTM after the decision
with the pooled views and the move input of the chosen action (pre-training's "next").

Choices the paper leaves open:
- u_d of a candidate: the (standardised) feature of the view the direction falls in,
  concatenated with [sin d, cos d, sin e, cos e] of the direction itself (d relative to the
  agent's heading), as Fried et al. (2018); u of STOP is a learned vector of the same size.
  Column 0 of the logits is STOP, column k + 1 candidate k.
- Move inputs are [sin d, cos d, sin e, 0] of a chosen direction and [0, 0, 0, 1] for STOP
  and for the start (the convention of PathGeometry).
- Attention is scaled dot-product in the key space: the query is a linear map of the query
  vector into the key size (text: the language encoder's output size; visual: the view
  size D + 4), softmax over the (masked) keys, the context the weighted sum of the keys.
- The value baseline b_t of RCM is a 2-layer MLP on the detached [h; c_text; c_visual], so
  the value regression does not shape the policy's features.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import Tensor, nn

from altr.models.init import init_module, preserve_global_rng
from altr.models.language import LanguageEncoder, LanguageEncoderConfig
from altr.models.visual import State, VisualEncoder, VisualEncoderConfig

STOP_MOVE = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class NavigatorConfig:
    language: LanguageEncoderConfig
    visual: VisualEncoderConfig
    proj_dim: int = 128  # size of the bilinear space of W_c and W_u
    value_hidden: int = 128
    updates_first: bool = True  # the step order of Fried et al. / RCM (see the module docstring)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> NavigatorConfig:
        return cls(language=LanguageEncoderConfig(**data["language"]), visual=VisualEncoderConfig(**data["visual"]),
                   proj_dim=data["proj_dim"], value_hidden=data["value_hidden"],
                   # checkpoints written before the step order was a choice decided first
                   updates_first=data.get("updates_first", False))


def attention(query: Tensor, keys: Tensor, mask: Tensor | None = None) -> tuple[Tensor, Tensor]:
    """Scaled dot-product attention of (B, E) queries over (B, N, E) keys -> ((B, E), (B, N))."""
    scores = torch.einsum("be,bne->bn", query, keys) / math.sqrt(keys.shape[-1])
    if mask is not None:
        scores = scores.masked_fill(~mask, float("-inf"))
    weights = torch.softmax(scores, dim=1)
    return torch.einsum("bn,bne->be", weights, keys), weights


@dataclass
class StepOutput:
    logits: Tensor  # (B, 1 + K): STOP, then the candidates; -inf where padded
    value: Tensor  # (B,) baseline b_t
    pooled: Tensor  # (B, D + 4) the pooled views (the LSTM input with the move)
    state: State | None = None  # h_t when the navigator updates first (None otherwise)


class Navigator(nn.Module):
    def __init__(self, cfg: NavigatorConfig, orientations: np.ndarray, *, generator: torch.Generator | None = None,
                 word_vectors: np.ndarray | None = None):
        super().__init__()
        self.cfg = cfg
        self.language = LanguageEncoder(cfg.language, generator=generator, word_vectors=word_vectors)
        self.visual = VisualEncoder(cfg.visual, orientations, generator=generator)
        hidden, text, view = cfg.visual.hidden, cfg.language.out_dim, cfg.visual.view_dim
        ctx = hidden + text + view
        with preserve_global_rng():
            self.text_query = nn.Linear(hidden, text)
            self.visual_query = nn.Linear(text, view)
            self.w_c = nn.Linear(ctx, cfg.proj_dim, bias=False)
            self.w_u = nn.Linear(view, cfg.proj_dim, bias=False)
            self.stop = nn.Parameter(torch.zeros(view))
            self.value = nn.Sequential(nn.Linear(ctx, cfg.value_hidden), nn.Tanh(), nn.Linear(cfg.value_hidden, 1))
        if generator is not None:
            for module in (self.text_query, self.visual_query, self.w_c, self.w_u, self.value):
                init_module(module, generator)
            with torch.no_grad():
                self.stop.normal_(0.0, 1.0 / math.sqrt(view), generator=generator)

    def encode_instructions(self, tokens: Tensor, lengths: Tensor) -> tuple[Tensor, Tensor]:
        return self.language(tokens, lengths)

    def initial_state(self, batch: int, device: torch.device | str) -> State:
        return self.visual.initial_state(batch, device)

    def act(self, text: Tensor, text_mask: Tensor, state: State, features: Tensor, orientations: Tensor,
            cand_view: Tensor, cand_orient: Tensor, cand_mask: Tensor, previous_move: Tensor | None = None) -> StepOutput:
        """Scores STOP and the candidates at one step (features (B, 36, D), orientations
        (B, 36, 4), cand_view (B, K) int64, cand_orient (B, K, 4), cand_mask (B, K) bool).
        A navigator that updates first needs `previous_move` (B, 4) and returns h_t in
        `state`; the other decides from `state` (h_{t-1}) and is advanced afterwards."""
        views = self.visual.views(features, orientations)
        pooled, _ = self.visual.pool(views, state)
        new_state = None
        if self.cfg.updates_first:
            if previous_move is None:
                raise ValueError("this navigator updates its state before deciding: pass previous_move")
            new_state = self.advance(pooled, previous_move, state)
            h = new_state[-1][0]
        else:
            h = state[-1][0]
        c_text, _ = attention(self.text_query(h), text, text_mask)
        c_visual, _ = attention(self.visual_query(c_text), views)
        ctx = torch.cat([h, c_text, c_visual], dim=-1)
        dim = self.cfg.visual.feature_dim
        index = cand_view.clamp(min=0)[..., None].expand(-1, -1, dim)
        cand_feat = torch.gather(views[..., :dim], 1, index)
        u = torch.cat([cand_feat, cand_orient.to(views.dtype)], dim=-1)
        u = torch.cat([self.stop.expand(u.shape[0], 1, -1), u], dim=1)
        logits = torch.einsum("bp,bkp->bk", self.w_c(ctx), self.w_u(u))
        valid = torch.cat([torch.ones_like(cand_mask[:, :1]), cand_mask], dim=1)
        logits = logits.masked_fill(~valid, float("-inf"))
        value = self.value(ctx.detach()).squeeze(-1)
        return StepOutput(logits=logits, value=value, pooled=pooled, state=new_state)

    def advance(self, pooled: Tensor, move: Tensor, state: State) -> State:
        """h_t = LSTM([pooled v_t; move input], h_{t-1}) (no move input if the encoder reads none)."""
        lstm_input = torch.cat([pooled, move.to(pooled.dtype)], dim=-1) if self.cfg.visual.move_dim else pooled
        return self.visual.step(lstm_input, state)


def start_moves(batch: int) -> np.ndarray:
    """(B, 4) the previous-move input at t = 0 (no move yet), as pre-training's "previous"."""
    return np.tile(np.asarray(STOP_MOVE, dtype=np.float32), (batch, 1))


def move_inputs(actions: np.ndarray, cand_orient: np.ndarray) -> np.ndarray:
    """(B, 4) move inputs of the chosen actions (env convention: -1 = STOP, k = candidate k):
    [sin d, cos d, sin e, 0] of the chosen direction, [0, 0, 0, 1] for STOP."""
    out = np.tile(np.asarray(STOP_MOVE, dtype=np.float32), (len(actions), 1))
    go = np.flatnonzero(actions >= 0)
    if len(go):
        chosen = cand_orient[go, actions[go]]
        out[go, 0], out[go, 1], out[go, 2], out[go, 3] = chosen[:, 0], chosen[:, 1], chosen[:, 2], 0.0
    return out
