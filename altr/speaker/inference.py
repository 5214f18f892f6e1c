"""Using a trained speaker: loading it from a run directory, and writing instructions for
any paths (validation splits, sampled augmentation paths) in batches."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from altr.data.features.table import FeatureTable
from altr.data.orientation import PathGeometry
from altr.data.vocab import Vocab
from altr.speaker.batches import PathLike, path_batch
from altr.speaker.config import SpeakerConfig
from altr.speaker.decode import beam_search, greedy_decode
from altr.speaker.model import Speaker, SpeakerModelConfig

CHECKPOINT_FORMAT = "altr-speaker/1"


@dataclass(frozen=True)
class Generated:
    words: list[str]  # the instruction's tokens, without <EOS>
    log_prob: float  # total log-probability of the sequence under the speaker
    ended: bool  # it ended with <EOS> (else it was cut at max_decode_len)

    @property
    def text(self) -> str:
        return " ".join(self.words)


@dataclass
class SpeakerInputs:
    """What a speaker reads besides its weights: vocabulary, features, path geometry."""

    vocab: Vocab
    table: FeatureTable
    geometry: PathGeometry


def open_inputs(data: Any, cfg: SpeakerConfig, vocab: Vocab, scans: Sequence[str]) -> SpeakerInputs:
    """Features of `scans` (the config's source) and the view convention over `data.world`."""
    store = data.features(cfg.feature_source, cfg.feature_path or None)
    table = FeatureTable(store, data.world, sorted(set(scans)), cfg.prefetch_mb)
    return SpeakerInputs(vocab, table, PathGeometry(data.world, frame="arrival", move_input="next"))


def load_speaker(run_dir: str | Path, device: str = "cpu") -> tuple[Speaker, SpeakerConfig, Vocab]:
    """The speaker of a finished (or checkpointed) run, its config and vocabulary."""
    from altr.data import view_orientations
    from altr.training import read_checkpoint

    state = read_checkpoint(run_dir, CHECKPOINT_FORMAT, "altr speaker")
    cfg = SpeakerConfig.from_dict(state["config"])
    model = Speaker(SpeakerModelConfig.from_dict(state["model_config"]), view_orientations())
    model.load_state_dict(state["model"])
    return model.to(device).eval(), cfg, Vocab(state["vocab"])


@torch.no_grad()
def generate(model: Speaker, inputs: SpeakerInputs, items: Sequence[PathLike], *, beam: int = 1,
             max_len: int = 80, decode_unk: bool = False, batch_size: int = 64) -> list[Generated]:
    """One instruction per path, greedy (`beam` 1) or by beam search, in the items' order."""
    was_training = model.training
    model.eval()
    device = next(model.parameters()).device
    out: list[Generated] = []
    try:
        for start in range(0, len(items), batch_size):
            chunk = items[start : start + batch_size]
            batch = path_batch(chunk, inputs.table, inputs.geometry).to(device)
            enc = model.encode(*batch.inputs())
            if beam == 1:
                decoded = greedy_decode(model, enc, max_len, decode_unk=decode_unk)
            else:
                decoded = beam_search(model, enc, beam, max_len, decode_unk=decode_unk)
            for ids, log_prob, ended in zip(decoded.tokens, decoded.log_prob.tolist(), decoded.ended, strict=True):
                out.append(Generated([inputs.vocab.tokens[i] for i in ids], float(log_prob), ended))
    finally:
        model.train(was_training)
    return out
