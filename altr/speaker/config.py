"""`SpeakerConfig`: the one flat, typed configuration of speaker training (Fried et al. 2018,
"Speaker-Follower Models for Vision-and-Language Navigation"), and its scale presets.

The model (altr.speaker.model) reads a path and writes an instruction. Choices Fried et al.
leave open (the paper describes the speaker in a few sentences; where their released code
fixes a value, the "paper" preset takes it from there and says so), stated once here:

- Input steps: one per viewpoint of the path (L = edges + 1). At step t the 36 views of
  viewpoint t carry orientations relative to the agent's heading on arrival there (the R2R
  item's `heading` at t = 0): the view convention of pre-training and the agents
  (altr.data.orientation.PathGeometry). The action of step t is the move input of the next
  move, [sin d, cos d, sin e, 0] with d the turn relative to the arrival heading, and
  [0, 0, 0, 1] (STOP) at the last viewpoint. Fried et al. embed the action with the image
  feature of the chosen direction; with the relative view orientations the pooling below can
  find that view itself.
- Pooling: scaled dot-product attention over the 36 views whose query is
  W_h h_{t-1} + W_m move_t (the encoder's previous top state and the action taken at t), so
  the pooled view can follow the direction of travel. The pooled view and the move input
  are the LSTM input (the visual encoder of pre-training, `altr.models.VisualEncoder`,
  supplies the view preparation and the LSTM; only the query is the speaker's own).
- Unidirectional encoder LSTM (the released code's default). The decoder starts from
  h_0 = tanh(W h_L), c_0 = c_L of the encoder's last real step.
- Decoder: word embedding (GloVe-initialised when the data dir has vectors, as the agents;
  the released code learns 256-d embeddings from scratch), dropout, an LSTM cell, dropout,
  Luong "general" attention over the encoder states (h~ = tanh(W [context; h])), a linear
  layer to the R2R vocabulary. No input feeding. There is no <BOS> token in the R2R
  vocabulary, so the first input is a learned start vector. <PAD> is never predicted
  (its logit is -inf).
- Training: teacher forcing, cross-entropy per token (mean over the batch's real tokens),
  instructions truncated to `max_tokens` (80, as R2R) with <EOS> kept. One example per
  instruction: a path with 3 instructions gives 3 examples.
- Decoding: greedy and beam search (beam size a parameter) rank by the total log-probability
  of the sequence, no length normalisation, so beam 1 is greedy. Every sequence has at least
  one word (<EOS> is not allowed first), at most `max_decode_len` tokens; <UNK> is not
  emitted unless `decode_unk` (the written instruction is meant to be read by a follower;
  the reported log-probability is still the model's, over the full vocabulary).
- Validation: corpus BLEU-4 (sacrebleu) of greedy decoding against all references of each
  path, one hypothesis per path (altr.speaker.bleu).

Presets: "paper" has the released code's sizes and optimiser (hidden 512, Adam lr 1e-4,
weight decay 5e-4, batch 100, 20,000 iterations, dropout 0.5; 300-d GloVe embeddings
instead of 256-d learned ones, so the speaker reads the vocabulary as the agents do).
"smoke" and "default" shrink the towers and the budget and use Adam at 3e-3 without weight
decay (at 1e-4 a few hundred steps barely leave the unigram distribution). "real" fits the
real data on 2 busy CPU cores in about 15 minutes (see its comment).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from altr.training.config import RunConfig

FEATURE_NORMS = ("per_dim", "global", "none")
SPLITS = ("val_seen", "val_unseen")
NON_SEMANTIC = RunConfig.NON_SEMANTIC


@dataclass
class SpeakerConfig(RunConfig):
    # Inputs
    glove: bool = True  # initialise the word embeddings from the data dir's GloVe when present
    # Model sizes
    hidden: int = 512  # encoder and decoder LSTMs
    encoder_layers: int = 1
    attn_dim: int = 128  # view pooling
    dropout: float = 0.5  # decoder embeddings and states, encoder outputs
    # Decoding
    max_decode_len: int = 80
    decode_unk: bool = False
    # Optimisation
    batch_size: int = 100
    steps: int = 20_000
    lr: float = 1e-4
    weight_decay: float = 5e-4
    # Validation (BLEU-4 of greedy decoding, one hypothesis per path)
    val_splits: tuple[str, ...] = SPLITS
    val_max_paths: int = 0  # 0 = all; else the first N paths of each split

    def __post_init__(self) -> None:
        if isinstance(self.val_splits, str):
            self.val_splits = tuple(v for v in self.val_splits.split(",") if v)
        if not isinstance(self.val_splits, list | tuple):
            raise ValueError(f"SpeakerConfig: val_splits must be a list of split names, got {self.val_splits!r}")
        self.val_splits = tuple(self.val_splits)
        self.validate()

    def validate(self) -> None:
        def bad(msg: str) -> None:
            raise ValueError(f"SpeakerConfig: {msg}")

        for f in fields(self):  # a value of the wrong type (e.g. from --set) is named, not a TypeError later
            value, default = getattr(self, f.name), f.default
            if isinstance(default, bool):
                ok = isinstance(value, bool)
            elif isinstance(default, int):
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif isinstance(default, float):
                ok = isinstance(value, int | float) and not isinstance(value, bool)
            elif isinstance(default, str):
                ok = isinstance(value, str)
            else:
                ok = all(isinstance(v, str) for v in value)
            if not ok:
                bad(f"{f.name} must be of the type of its default {default!r}, got {value!r}")

        if self.feature_norm not in FEATURE_NORMS:
            bad(f"feature_norm must be one of {FEATURE_NORMS}, got {self.feature_norm!r}")
        unknown = [s for s in self.val_splits if s not in SPLITS]
        if unknown:
            bad(f"val_splits must be among {SPLITS}, got {list(self.val_splits)}")
        for name in ("embed_dim", "hidden", "encoder_layers", "attn_dim", "max_tokens", "max_decode_len",
                     "batch_size", "steps", "threads", "checkpoint_every", "log_every"):
            if getattr(self, name) < 1:
                bad(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.max_tokens < 2:
            bad(f"max_tokens must leave room for a word and <EOS>, got {self.max_tokens}")
        for name in ("dropout", "view_dropout"):
            if not 0.0 <= getattr(self, name) < 1.0:
                bad(f"{name} must lie in [0, 1), got {getattr(self, name)}")
        for name in ("lr", "weight_decay", "grad_clip", "prefetch_mb"):
            if not getattr(self, name) >= 0.0:  # also rejects NaN
                bad(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("max_train_instructions", "val_max_paths", "eval_every"):
            if getattr(self, name) < 0:
                bad(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.checkpoint_every % self.log_every:
            # a resumed run restarts its logging window at the checkpoint: keep windows aligned
            bad(f"checkpoint_every ({self.checkpoint_every}) must be a multiple of log_every ({self.log_every})")



_SMALL = dict(hidden=64, attn_dim=32, lr=3e-3, weight_decay=0.0, dropout=0.3)

PRESETS: dict[str, dict[str, Any]] = {
    # Seconds on one CPU core: a tiny speaker, a short run, few validation paths.
    "smoke": dict(_SMALL, batch_size=16, steps=80, checkpoint_every=40, log_every=10, val_max_paths=24,
                  max_decode_len=40),
    # The embedded default world in a few CPU minutes (1,000 steps: 181 s beside another run,
    # val-unseen BLEU-4 27.7 against 13.9 for the copy baseline).
    "default": dict(_SMALL, hidden=128, attn_dim=64, batch_size=32, steps=1000, checkpoint_every=250,
                    log_every=25),
    # The real data on 2 shared CPU cores in about 15 minutes: the word-grounded object features
    # with one global scale and view dropout 0.3 (the agents' real preset), a 256-unit speaker,
    # batch 50 for 2,000 steps, about 7 epochs of the 14,039 train instructions.
    "real": dict(hidden=256, attn_dim=64, lr=1e-3, weight_decay=0.0, dropout=0.3, batch_size=50, steps=2000,
                 checkpoint_every=500, log_every=50, feature_source="sight", feature_norm="global",
                 view_dropout=0.3),
    # The real recipe for 800 steps (about 3 epochs; 518 s with another run beside it), the
    # speaker of the 2.5-hour real-data reproduction (`--scale real_quick`).
    "real_quick": dict(hidden=256, attn_dim=64, lr=1e-3, weight_decay=0.0, dropout=0.3, batch_size=50, steps=800,
                       checkpoint_every=400, log_every=50, feature_source="sight", feature_norm="global",
                       view_dropout=0.3),
    # The released code's sizes and optimiser (see the module docstring); grounded objects, as
    # every real-data preset of this package, since there are no images.
    "paper": dict(batch_size=100, steps=20_000, lr=1e-4, weight_decay=5e-4, dropout=0.5, hidden=512,
                  checkpoint_every=5000, log_every=100, feature_source="sight", feature_norm="global"),
}


def _defaults_are_valid() -> None:  # executed at import: a broken preset fails loudly
    for scale in PRESETS:
        SpeakerConfig.preset(scale)


SpeakerConfig.PRESETS = PRESETS
_defaults_are_valid()
