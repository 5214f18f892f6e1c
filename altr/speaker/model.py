"""The speaker of Fried et al. (2018): an encoder over the steps of a path and an attentive
LSTM decoder over the R2R vocabulary (the choices are stated in altr.speaker.config).

    encoder, step t of L (viewpoint t of the path):
        v_{t,1..36} = VisualEncoder.views(features_t, orientations_t)   (relative to the arrival heading)
        q_t         = W_h h_{t-1} + W_m m_t                              (m_t: move input of the next move; STOP last)
        pooled_t    = sum_i softmax_i(q_t . W_k v_{t,i} / sqrt(a)) v_{t,i}
        h_t         = LSTM([pooled_t; m_t], h_{t-1})
    decoder, word i:
        s_0 = (tanh(W h_L), c_L);   x_0 = a learned start vector, x_i = embed(w_{i-1})
        s_i = LSTM(dropout(x_i), s_{i-1})
        h~_i = tanh(W_o [sum_t alpha_{i,t} h_t; dropout(h_i)]),  alpha_i = softmax_t(h_t . W_a dropout(h_i))
        p(w_i) = softmax(W_v h~_i)                                      (<PAD> excluded)

The model never imports a trainer; decoding (greedy, beam search) is in altr.speaker.decode.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import Tensor, nn

from altr.data.orientation import MOVE_DIM
from altr.models.init import init_module, preserve_global_rng
from altr.models.language import load_word_vectors
from altr.models.visual import VisualEncoder, VisualEncoderConfig


@dataclass(frozen=True)
class SpeakerModelConfig:
    vocab_size: int
    feature_dim: int  # D, the image feature size before the 4 orientation values
    # The sizes, declared by SpeakerConfig (its presets) and given here by the trainer
    hidden: int
    encoder_layers: int
    attn_dim: int
    embed_dim: int = 300
    dropout: float = 0.5
    view_dropout: float = 0.0
    pad_id: int = 0
    unk_id: int = 1
    eos_id: int = 2

    def visual(self) -> VisualEncoderConfig:
        return VisualEncoderConfig(feature_dim=self.feature_dim, hidden=self.hidden, layers=self.encoder_layers,
                                   attn_dim=self.attn_dim, move_dim=MOVE_DIM, view_dropout=self.view_dropout)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> SpeakerModelConfig:
        return cls(**data)


@dataclass
class Encoded:
    """The encoder's output for B paths: what every decoding step attends to."""

    context: Tensor  # (B, L, H) top-layer states, zero at padded steps
    mask: Tensor  # (B, L) bool, true at real steps
    h: Tensor  # (B, H) initial decoder state
    c: Tensor  # (B, H)

    def repeat(self, k: int) -> Encoded:
        """Each path k times in a row (b * k + j), for beam search."""
        return Encoded(*(t.repeat_interleave(k, dim=0) for t in (self.context, self.mask, self.h, self.c)))


DecoderState = tuple[Tensor, Tensor]


class Speaker(nn.Module):
    """Path (features (B, L, 36, D), orientations (B, L, 36, 4), moves (B, L, 4), step_mask
    (B, L)) -> word logits. `forward` is teacher forcing; `encode` + `step` drive decoding."""

    def __init__(self, cfg: SpeakerModelConfig, orientations: np.ndarray, *,
                 generator: torch.Generator | None = None, word_vectors: np.ndarray | None = None):
        super().__init__()
        self.cfg = cfg
        self.visual = VisualEncoder(cfg.visual(), orientations, generator=generator)
        h = cfg.hidden
        with preserve_global_rng():
            self.move_query = nn.Linear(MOVE_DIM, cfg.attn_dim, bias=False)
            self.init_h = nn.Linear(h, h)
            self.embedding = nn.Embedding(cfg.vocab_size, cfg.embed_dim, padding_idx=cfg.pad_id)
            self.start = nn.Parameter(torch.zeros(cfg.embed_dim))
            self.lstm = nn.LSTM(cfg.embed_dim, h, batch_first=True)
            self.attn_in = nn.Linear(h, h, bias=False)
            self.attn_out = nn.Linear(2 * h, h, bias=False)
            self.out = nn.Linear(h, cfg.vocab_size)
        if generator is not None:
            for module in (self.move_query, self.init_h, self.embedding, self.lstm, self.attn_in, self.attn_out,
                           self.out):
                init_module(module, generator)
            with torch.no_grad():
                self.start.normal_(0.0, 1.0, generator=generator)
        if word_vectors is not None:
            self.load_word_vectors(word_vectors)

    def load_word_vectors(self, vectors: np.ndarray) -> None:
        """Initialise the word embeddings from (vocab_size, embed_dim) vectors (e.g. GloVe)."""
        load_word_vectors(self.embedding, vectors, self.cfg.pad_id)

    # ------------------------------------------------------------------ encoder
    def encode(self, features: Tensor, orientations: Tensor, moves: Tensor, step_mask: Tensor) -> Encoded:
        batch, length = step_mask.shape
        if features.shape[:2] != (batch, length) or moves.shape != (batch, length, MOVE_DIM):
            raise ValueError(f"Speaker.encode: features {tuple(features.shape)} and moves {tuple(moves.shape)} "
                             f"must be (B, L, 36, D) and (B, L, {MOVE_DIM}) with step_mask (B, L) = {(batch, length)}")
        mask = step_mask.bool()
        if not bool(mask[:, 0].all()):
            raise ValueError("Speaker.encode: every path needs at least one step")
        visual = self.visual
        views = visual.views(features, orientations)
        moves = moves.to(views.dtype)
        keys = visual.key(views)  # (B, L, 36, a)
        state = visual.initial_state(batch, views.device)
        outputs = []
        for t in range(length):
            q = visual.query(state[-1][0]) + self.move_query(moves[:, t])
            weights = torch.softmax(torch.einsum("ba,bva->bv", q, keys[:, t]) / math.sqrt(self.cfg.attn_dim), dim=1)
            pooled = torch.einsum("bv,bvd->bd", weights, views[:, t])
            new_state = visual.step(torch.cat([pooled, moves[:, t]], dim=-1), state)
            keep = mask[:, t, None]  # padded steps leave the state unchanged
            state = [(torch.where(keep, h1, h0), torch.where(keep, c1, c0))
                     for (h1, c1), (h0, c0) in zip(new_state, state, strict=True)]
            outputs.append(state[-1][0] * keep)
        context = nn.functional.dropout(torch.stack(outputs, 1), self.cfg.dropout, training=self.training)
        h_last, c_last = state[-1]
        return Encoded(context=context, mask=mask, h=torch.tanh(self.init_h(h_last)), c=c_last)

    # ------------------------------------------------------------------ decoder
    def initial_state(self, enc: Encoded) -> DecoderState:
        return enc.h, enc.c

    def step(self, previous: Tensor | None, state: DecoderState, enc: Encoded) -> tuple[Tensor, DecoderState]:
        """One decoder step: `previous` (B,) word ids (None at the first word) -> (logits
        (B, V) with <PAD> at -inf, new state)."""
        if previous is None:
            x = self.start.expand(enc.h.shape[0], -1)
        else:
            x = self.embedding(previous)
        logits, state = self._decode(x[:, None], state, enc)
        return logits[:, 0], state

    def _decode(self, x: Tensor, state: DecoderState, enc: Encoded) -> tuple[Tensor, DecoderState]:
        """Inputs (B, n, E) from `state` -> logits (B, n, V), the state after the last. Without
        input feeding the LSTM runs over all n inputs in one call; attention is per position."""
        drop = self.cfg.dropout
        h0, c0 = state
        out, (h, c) = self.lstm(nn.functional.dropout(x, drop, training=self.training), (h0[None], c0[None]))
        query = nn.functional.dropout(out, drop, training=self.training)
        scores = torch.einsum("bnh,blh->bnl", self.attn_in(query), enc.context)
        weights = torch.softmax(scores.masked_fill(~enc.mask[:, None, :], float("-inf")), dim=-1)
        context = torch.einsum("bnl,blh->bnh", weights, enc.context)
        logits = self.out(torch.tanh(self.attn_out(torch.cat([context, query], dim=-1))))
        pad = torch.tensor([self.cfg.pad_id], device=logits.device)
        return logits.index_fill(2, pad, float("-inf")), (h[0], c[0])

    def forward(self, features: Tensor, orientations: Tensor, moves: Tensor, step_mask: Tensor,
                targets: Tensor) -> Tensor:
        """Teacher forcing: (B, n) target ids (padded with <PAD>) -> (B, n, V) logits, the
        word at position i predicted from the words before it."""
        enc = self.encode(features, orientations, moves, step_mask)
        batch = targets.shape[0]
        inputs = torch.cat([self.start.expand(batch, 1, -1), self.embedding(targets[:, :-1])], dim=1)
        return self._decode(inputs, self.initial_state(enc), enc)[0]
