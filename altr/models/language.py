"""Language encoder of the paper (Sec. 4.3): GloVe-initialised, fine-tuned word embeddings and
a bidirectional LSTM whose forward and backward outputs are combined by sigma (Eqs. 2-4).

sigma is a learned combination: h_t = tanh(W [h_fwd; h_bwd] + b), a linear layer on the
concatenation of the two directions' outputs of the top layer followed by tanh. Padding is
handled with pack_padded_sequence, so the backward direction starts at each sentence's own last
token and padded positions never influence real ones; outputs at padded positions are zero.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import Tensor, nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from altr.models.init import init_module, preserve_global_rng


@torch.no_grad()
def load_word_vectors(embedding: nn.Embedding, vectors: np.ndarray, pad_id: int) -> None:
    """Copy (vocab_size, embed_dim) vectors (e.g. GloVe) into `embedding`, the padding row
    zeroed; a wrong shape or a NaN / inf is an error. Shared by every model with word embeddings."""
    expected = (embedding.num_embeddings, embedding.embedding_dim)
    if tuple(vectors.shape) != expected:
        raise ValueError(f"word vectors have shape {tuple(vectors.shape)}, expected {expected}")
    if not np.isfinite(vectors).all():
        raise ValueError("word vectors contain NaN or inf")
    embedding.weight.copy_(torch.as_tensor(vectors, dtype=embedding.weight.dtype))
    embedding.weight[pad_id].zero_()


@dataclass(frozen=True)
class LanguageEncoderConfig:
    """Sizes of the language tower. Paper: 300-d GloVe, 2 layers, 256 units per direction."""

    vocab_size: int
    embed_dim: int = 300
    hidden: int = 256
    layers: int = 2
    out_dim: int = 512  # size of h_t^X after sigma
    pad_id: int = 0

    def to_dict(self) -> dict:
        return asdict(self)


class LanguageEncoder(nn.Module):
    """tokens (B, n) int64 padded with pad_id, lengths (B,) -> (H^X (B, n, out_dim), mask (B, n))."""

    def __init__(
        self,
        cfg: LanguageEncoderConfig,
        *,
        generator: torch.Generator | None = None,
        word_vectors: np.ndarray | None = None,
    ):
        super().__init__()
        self.cfg = cfg
        with preserve_global_rng():
            self.embedding = nn.Embedding(cfg.vocab_size, cfg.embed_dim, padding_idx=cfg.pad_id)
            self.lstm = nn.LSTM(cfg.embed_dim, cfg.hidden, num_layers=cfg.layers, bidirectional=True, batch_first=True)
            self.combine = nn.Linear(2 * cfg.hidden, cfg.out_dim)
        if generator is not None:
            init_module(self, generator)
        if word_vectors is not None:
            self.load_word_vectors(word_vectors)

    def load_word_vectors(self, vectors: np.ndarray) -> None:
        """Initialise the embedding table from (vocab_size, embed_dim) vectors (e.g. GloVe)."""
        load_word_vectors(self.embedding, vectors, self.cfg.pad_id)

    def forward(self, tokens: Tensor, lengths: Tensor) -> tuple[Tensor, Tensor]:
        if tokens.dim() != 2 or lengths.shape != (tokens.shape[0],):
            raise ValueError(f"LanguageEncoder: tokens {tuple(tokens.shape)} must be (B, n) and lengths (B,), got {tuple(lengths.shape)}")
        n = tokens.shape[1]
        lengths_cpu = lengths.detach().to("cpu", torch.int64)
        if bool((lengths_cpu < 1).any()) or bool((lengths_cpu > n).any()):
            raise ValueError(f"LanguageEncoder: lengths must be in 1..{n}, got {lengths_cpu.tolist()}")
        embedded = self.embedding(tokens)
        packed = pack_padded_sequence(embedded, lengths_cpu, batch_first=True, enforce_sorted=False)
        out, _ = self.lstm(packed)
        out, _ = pad_packed_sequence(out, batch_first=True, total_length=n)
        mask = torch.arange(n, device=tokens.device)[None, :] < lengths.to(tokens.device)[:, None]
        states = torch.tanh(self.combine(out)) * mask[..., None]
        return states, mask
