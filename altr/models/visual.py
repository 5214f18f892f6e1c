"""Visual encoder of the paper (Sec. 4.3, Eqs. 5-6): at each step t of a path the 36 view
features are attention-pooled with the previous state as the query, and the pooled vector
v_t drives a stacked LSTM, h_t^V = LSTM(v_t, h_{t-1}^V).

Choices (the paper leaves them open):
- A step is a viewpoint of the path; its input is the (36, D) panorama feature of that
  viewpoint, each view concatenated with [sin h, cos h, sin e, cos e] of the view itself, h
  relative to the agent's heading on arrival at the viewpoint (altr.data.orientation: the
  package's one view convention, shared with the agents and the speaker). Callers pass these
  per-step orientations; without them the encoder falls back to the absolute house-frame
  orientations of its `orientations` buffer (the ablation of that convention).
- Optional move input (`move_dim` > 0): a per-step vector about the path's move at that step
  (altr.data.orientation.PathGeometry: the turn of the next move relative to the arrival
  heading and its elevation), concatenated to the pooled view as the LSTM input. Without it
  the encoder cannot tell which way a path turned, so "turn left" cannot be grounded.
- Optional dropout on the image features (`view_dropout`, not the orientation part) in
  training: measured on the real data, unseen-house AUC is limited by overfitting to the 61
  training houses, not by budget.
- Attention(h_{t-1}, v_{t,1..36}): scaled dot product in an `attn_dim`-sized space (the
  paper's 128-unit cross-modal attention layer), q = W_q h_{t-1} (top LSTM layer),
  k_i = W_k v_{t,i}, weights softmax_i(q.k_i / sqrt(attn_dim)), v_t = sum_i w_i v_{t,i} (the
  raw view features plus orientation, size D + 4). h_0 = c_0 = 0.
- Padded steps (shorter paths in a batch) leave the state unchanged and output zeros; the
  LSTM is causal, so real steps never see padding.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import Tensor, nn

from altr.models.init import init_module, preserve_global_rng

N_VIEWS = 36


@dataclass(frozen=True)
class VisualEncoderConfig:
    """Sizes of the visual tower. Paper: 2-layer LSTM of 512 units, 128-unit attention."""

    feature_dim: int  # D, the image feature size before the 4 orientation values
    hidden: int = 512
    layers: int = 2
    attn_dim: int = 128
    move_dim: int = 0  # size of the per-step move input (0 = none; altr.data.orientation.MOVE_DIM)
    view_dropout: float = 0.0  # dropout on the image features in training

    @property
    def view_dim(self) -> int:
        return self.feature_dim + 4

    def to_dict(self) -> dict:
        return asdict(self)


State = list[tuple[Tensor, Tensor]]


class VisualEncoder(nn.Module):
    """features (B, L, 36, D), step_mask (B, L) -> (H^V (B, L, hidden), v (B, L, D + 4),
    attention weights (B, L, 36))."""

    orientations: Tensor
    feature_mean: Tensor
    feature_std: Tensor

    def __init__(
        self,
        cfg: VisualEncoderConfig,
        orientations: np.ndarray,
        *,
        generator: torch.Generator | None = None,
    ):
        super().__init__()
        if tuple(orientations.shape) != (N_VIEWS, 4):
            raise ValueError(f"orientations must be (36, 4), got {tuple(orientations.shape)}")
        self.cfg = cfg
        # A buffer, so a saved encoder carries the view convention it was trained with.
        self.register_buffer("orientations", torch.as_tensor(np.asarray(orientations, dtype=np.float32)))
        # Per-dimension standardisation of the image features (identity unless set): sparse
        # features of small magnitude otherwise barely move the LSTM away from its biases.
        self.register_buffer("feature_mean", torch.zeros(cfg.feature_dim))
        self.register_buffer("feature_std", torch.ones(cfg.feature_dim))
        with preserve_global_rng():
            self.query = nn.Linear(cfg.hidden, cfg.attn_dim)
            self.key = nn.Linear(cfg.view_dim, cfg.attn_dim)
            self.cells = nn.ModuleList(
                nn.LSTMCell(cfg.view_dim + cfg.move_dim if i == 0 else cfg.hidden, cfg.hidden)
                for i in range(cfg.layers)
            )
        if generator is not None:
            init_module(self, generator)

    def initial_state(self, batch: int, device: torch.device | str) -> State:
        zeros = torch.zeros(batch, self.cfg.hidden, device=device)
        return [(zeros, zeros) for _ in range(self.cfg.layers)]

    @torch.no_grad()
    def set_feature_normalisation(self, mean: np.ndarray, std: np.ndarray) -> None:
        """Standardise features as (x - mean) / std from now on (dimensions with std ~ 0 are
        only centred)."""
        mean_t = torch.as_tensor(np.asarray(mean, dtype=np.float32))
        std_t = torch.as_tensor(np.asarray(std, dtype=np.float32))
        if mean_t.shape != (self.cfg.feature_dim,) or std_t.shape != (self.cfg.feature_dim,):
            raise ValueError(f"feature normalisation must be ({self.cfg.feature_dim},) vectors")
        if not (torch.isfinite(mean_t).all() and torch.isfinite(std_t).all()):
            raise ValueError("feature normalisation contains NaN or inf")
        self.feature_mean.copy_(mean_t)
        self.feature_std.copy_(torch.where(std_t > 1e-6, std_t, torch.ones_like(std_t)))

    def views(self, features: Tensor, orientations: Tensor | None = None) -> Tensor:
        """Standardise, drop out (training only) and append the orientation feature:
        (..., 36, D) -> (..., 36, D + 4). `orientations` (..., 36, 4) per step; None = the
        absolute orientations of the buffer."""
        if features.shape[-2:] != (N_VIEWS, self.cfg.feature_dim):
            raise ValueError(f"VisualEncoder: features end in {tuple(features.shape[-2:])}, expected (36, {self.cfg.feature_dim})")
        features = (features - self.feature_mean) / self.feature_std
        if self.cfg.view_dropout > 0:
            features = nn.functional.dropout(features, self.cfg.view_dropout, training=self.training)
        if orientations is None:
            orient = self.orientations.to(features.dtype).expand(*features.shape[:-2], N_VIEWS, 4)
        else:
            if orientations.shape != (*features.shape[:-1], 4):
                raise ValueError(f"VisualEncoder: orientations {tuple(orientations.shape)} must be "
                                 f"{(*features.shape[:-1], 4)}")
            orient = orientations.to(features.dtype)
        return torch.cat([features, orient], dim=-1)

    def pool(self, views: Tensor, state: State) -> tuple[Tensor, Tensor]:
        """Attention pooling of (B, 36, D + 4) views with the top layer's hidden state as the
        query. Returns (v_t (B, D + 4), weights (B, 36))."""
        q = self.query(state[-1][0])
        k = self.key(views)
        weights = torch.softmax(torch.einsum("ba,bva->bv", q, k) / math.sqrt(self.cfg.attn_dim), dim=1)
        return torch.einsum("bv,bvd->bd", weights, views), weights

    def step(self, pooled: Tensor, state: State) -> State:
        """One LSTM step on the pooled input; returns the new per-layer (h, c) state."""
        new_state: State = []
        x = pooled
        for cell, (h, c) in zip(self.cells, state, strict=True):
            h, c = cell(x, (h, c))
            new_state.append((h, c))
            x = h
        return new_state

    def forward(
        self, features: Tensor, step_mask: Tensor, orientations: Tensor | None = None, moves: Tensor | None = None
    ) -> tuple[Tensor, Tensor, Tensor]:
        if features.dim() != 4 or step_mask.shape != features.shape[:2]:
            raise ValueError(
                f"VisualEncoder: features {tuple(features.shape)} must be (B, L, 36, D) and "
                f"step_mask (B, L), got {tuple(step_mask.shape)}"
            )
        return self.encode_views(self.views(features, orientations), step_mask, moves)

    def encode_views(self, views: Tensor, step_mask: Tensor, moves: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
        """The recurrence over prepared views (B, L, 36, D + 4) (see `views`) and move inputs
        (B, L, move_dim): (H^V, pooled v, attention weights)."""
        batch, length = step_mask.shape
        move_inputs = None
        if self.cfg.move_dim:
            if moves is None or moves.shape != (batch, length, self.cfg.move_dim):
                got = None if moves is None else tuple(moves.shape)
                raise ValueError(f"VisualEncoder: this encoder reads move inputs (B, L, {self.cfg.move_dim}), got {got}")
            move_inputs = moves.to(views.dtype)
        mask = step_mask.bool()
        state = self.initial_state(batch, views.device)
        outputs, pooled_all, weights_all = [], [], []
        for t in range(length):
            pooled, weights = self.pool(views[:, t], state)
            lstm_input = pooled if move_inputs is None else torch.cat([pooled, move_inputs[:, t]], dim=-1)
            new_state = self.step(lstm_input, state)
            keep = mask[:, t, None]
            state = [(torch.where(keep, h1, h0), torch.where(keep, c1, c0)) for (h1, c1), (h0, c0) in zip(new_state, state, strict=True)]
            outputs.append(state[-1][0] * keep)
            pooled_all.append(pooled * keep)
            weights_all.append(weights * keep)
        return torch.stack(outputs, 1), torch.stack(pooled_all, 1), torch.stack(weights_all, 1)
