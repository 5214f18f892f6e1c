"""How likely a trained speaker finds a given instruction for a given path: the
teacher-forced log-probability of the instruction's words (and <EOS>) under the speaker.

It is the alternative ranker of augmented data beside the CMA score (Table 2's control): a
pair the speaker itself would write scores high whether or not the words fit the path.
The total log-probability falls with every word, so a ranking by it mostly sorts by length;
`per_word` (the total over the number of predicted tokens) is the length-normalised form.
Instructions are cut to the speaker's `max_tokens`, as in its training.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from altr.speaker.batches import PathLike, path_batch, target_ids
from altr.speaker.losses import token_log_probs

BATCH_SIZE = 64


@dataclass(frozen=True)
class SpeakerScores:
    total: np.ndarray  # (N,) log-probability of each instruction (words + <EOS>)
    per_word: np.ndarray  # (N,) total / number of predicted tokens

    def __len__(self) -> int:
        return len(self.total)


@torch.no_grad()
def score_instructions(run_dir: str | Path, data_dir: str | Path, items: Sequence[PathLike],
                       texts: Sequence[str], *, device: str = "cpu") -> SpeakerScores:
    """Teacher-forced log-probabilities of `texts[i]` for the path of `items[i]` under the
    speaker of `run_dir` (eval mode: no dropout, so the scores are deterministic)."""
    from altr.data import DataDir
    from altr.speaker.inference import load_speaker, open_inputs
    from altr.training import torch_threads

    if len(items) != len(texts):
        raise ValueError(f"score_instructions: {len(items)} paths but {len(texts)} instructions")
    if not items:
        return SpeakerScores(np.zeros(0), np.zeros(0))
    model, cfg, vocab = load_speaker(run_dir, device)
    data = data_dir if isinstance(data_dir, DataDir) else DataDir(data_dir)
    inputs = open_inputs(data, cfg, vocab, sorted({item.scan for item in items}))
    total, per_word = np.zeros(len(items)), np.zeros(len(items))
    with torch_threads(cfg.threads):
        for start in range(0, len(items), BATCH_SIZE):
            chunk = items[start : start + BATCH_SIZE]
            batch = path_batch(chunk, inputs.table, inputs.geometry).to(device)
            targets = target_ids(vocab, texts[start : start + BATCH_SIZE], cfg.max_tokens).to(device)
            logp = token_log_probs(model(*batch.inputs(), targets), targets, vocab.pad_id)
            counts = (targets != vocab.pad_id).sum(1).clamp(min=1)
            total[start : start + len(chunk)] = logp.sum(1).double().cpu().numpy()
            per_word[start : start + len(chunk)] = (logp.sum(1) / counts).double().cpu().numpy()
    return SpeakerScores(total, per_word)
