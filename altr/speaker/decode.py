"""Decoding instructions from a `Speaker`: greedy and beam search, each returning the word
ids of every sequence and its total log-probability under the model.

Both rank by the total log-probability (no length normalisation), so beam search with beam
1 is greedy decoding. The rules every decoded sequence follows (altr.speaker.config):
<PAD> never, <UNK> only with `decode_unk`, <EOS> not as the first word, at most `max_len`
ids (a sequence cut there has no <EOS> and `ended` false). A banned word is only skipped
when choosing: the log-probabilities summed are the model's, over the whole vocabulary.

Beam search keeps `beam` live hypotheses per path. At each step the 2 * beam best
one-word extensions are ranked; an <EOS> extension among the first `beam` finishes a
hypothesis, and the first `beam` others continue. A path is done once `beam` hypotheses
finished, or once its best finished score is at least every live score (log-probabilities
only fall as words are added, so nothing live can overtake it). The best finished
hypothesis is returned; one still live at `max_len` competes on its score too.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from altr.speaker.model import Encoded, Speaker


@dataclass
class Decoded:
    tokens: list[list[int]]  # word ids per sequence, without <EOS>
    log_prob: Tensor  # (B,) total log-probability, the <EOS> step included where it ended
    ended: list[bool]  # the sequence ended with <EOS> (else it was cut at max_len)


def banned_words(model: Speaker, step: int, decode_unk: bool, device: torch.device) -> Tensor:
    """Ids that may not be chosen at decoding step `step` (0-based)."""
    cfg = model.cfg
    ids = [cfg.pad_id] + ([] if decode_unk else [cfg.unk_id]) + ([cfg.eos_id] if step == 0 else [])
    return torch.tensor(ids, dtype=torch.int64, device=device)


def _choosable(log_probs: Tensor, model: Speaker, step: int, decode_unk: bool) -> Tensor:
    return log_probs.index_fill(1, banned_words(model, step, decode_unk, log_probs.device), float("-inf"))


@torch.no_grad()
def greedy_decode(model: Speaker, enc: Encoded, max_len: int, *, decode_unk: bool = False) -> Decoded:
    """The most probable word at every step, until <EOS> or `max_len` ids."""
    if max_len < 1:
        raise ValueError(f"max_len must be at least 1, got {max_len}")
    eos = model.cfg.eos_id
    batch = enc.h.shape[0]
    state = model.initial_state(enc)
    previous: Tensor | None = None
    total = torch.zeros(batch, dtype=torch.float64, device=enc.h.device)
    alive = torch.ones(batch, dtype=torch.bool, device=enc.h.device)
    tokens: list[list[int]] = [[] for _ in range(batch)]
    ended = [False] * batch
    for step in range(max_len):
        logits, state = model.step(previous, state, enc)
        log_probs = torch.log_softmax(logits, dim=-1)
        choice = _choosable(log_probs, model, step, decode_unk).argmax(dim=-1)
        picked = log_probs.gather(1, choice[:, None]).squeeze(1).to(torch.float64)
        total = total + torch.where(alive, picked, torch.zeros_like(picked))
        for b in torch.nonzero(alive).flatten().tolist():
            word = int(choice[b])
            if word == eos:
                ended[b] = True
            else:
                tokens[b].append(word)
        alive = alive & (choice != eos)
        if not bool(alive.any()):
            break
        previous = choice
    return Decoded(tokens=tokens, log_prob=total, ended=ended)


@torch.no_grad()
def beam_search(model: Speaker, enc: Encoded, beam: int, max_len: int, *, decode_unk: bool = False) -> Decoded:
    """The best sequence found by a beam of `beam` hypotheses per path (see the module
    docstring); beam 1 is `greedy_decode`."""
    if beam < 1:
        raise ValueError(f"beam size must be at least 1, got {beam}")
    if max_len < 1:
        raise ValueError(f"max_len must be at least 1, got {max_len}")
    eos, k = model.cfg.eos_id, beam
    batch, device = enc.h.shape[0], enc.h.device
    flat = enc.repeat(k)
    state = model.initial_state(flat)
    scores = torch.full((batch, k), float("-inf"), dtype=torch.float64, device=device)
    scores[:, 0] = 0.0  # one live hypothesis per path at the start
    history = torch.zeros((batch, k, 0), dtype=torch.int64, device=device)
    best = torch.full((batch,), float("-inf"), dtype=torch.float64, device=device)
    best_tokens: list[list[int]] = [[] for _ in range(batch)]
    best_ended = [False] * batch
    finished = torch.zeros(batch, dtype=torch.int64, device=device)
    done = torch.zeros(batch, dtype=torch.bool, device=device)
    previous: Tensor | None = None
    for step in range(max_len):
        logits, state = model.step(previous, state, flat)
        log_probs = _choosable(torch.log_softmax(logits, dim=-1), model, step, decode_unk).to(torch.float64)
        vocab = log_probs.shape[1]
        candidates = (scores[:, :, None] + log_probs.view(batch, k, vocab)).view(batch, k * vocab)
        n = min(2 * k, k * vocab)
        top_scores, top_index = candidates.topk(n, dim=1)
        source, word = top_index // vocab, top_index % vocab
        rank = torch.arange(n, device=device).expand(batch, n)
        is_eos = word == eos
        finishing = is_eos & (rank < k) & torch.isfinite(top_scores) & ~done[:, None]
        for b, r in torch.nonzero(finishing).tolist():
            finished[b] += 1
            if top_scores[b, r] > best[b]:
                best[b] = top_scores[b, r]
                best_tokens[b] = history[b, int(source[b, r])].tolist()
                best_ended[b] = True
        # The first k extensions that are not <EOS>, in rank order (each hypothesis has one
        # <EOS> extension, so at least k of the 2k are words).
        order = torch.where(is_eos, rank + n, rank).argsort(dim=1)[:, :k]
        scores = top_scores.gather(1, order)
        parent, chosen = source.gather(1, order), word.gather(1, order)
        history = torch.cat([history.gather(1, parent[:, :, None].expand(-1, -1, history.shape[2])),
                             chosen[:, :, None]], dim=2)
        rows = (torch.arange(batch, device=device)[:, None] * k + parent).flatten()
        state = (state[0][rows], state[1][rows])
        done = done | (finished >= k) | (best >= scores.max(dim=1).values)
        if bool(done.all()):
            break
        previous = chosen.flatten()
    for b in torch.nonzero(~done).flatten().tolist():  # cut at max_len: a live hypothesis may be best
        if scores[b, 0] > best[b]:
            best[b] = scores[b, 0]
            best_tokens[b] = history[b, 0].tolist()
            best_ended[b] = False
    return Decoded(tokens=best_tokens, log_prob=best, ended=best_ended)
