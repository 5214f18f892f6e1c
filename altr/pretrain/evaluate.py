"""Using a trained checkpoint: validation AUC of a split, the alignment matrix of one pair
(Figure 3) and scores of arbitrary instruction-path pairs (ranking R2R_aug, Table 2)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from altr.data.features.table import FeatureTable
from altr.data.orientation import PathGeometry
from altr.negative_kinds import NEGATIVE_KINDS
from altr.pretrain.batches import POSITIVE, Group, collate
from altr.pretrain.checkpoint import Pretrained, load_pretrained
from altr.pretrain.metrics import roc_auc
from altr.pretrain.scoring import score_groups, validation_groups
from altr.training import torch_threads


def _pretrained(model_or_checkpoint, device) -> Pretrained:
    if isinstance(model_or_checkpoint, Pretrained):
        return model_or_checkpoint
    checkpoint = getattr(model_or_checkpoint, "checkpoint", model_or_checkpoint)  # a TrainResult
    if isinstance(checkpoint, (str, Path)):
        return load_pretrained(checkpoint, device)
    raise TypeError(f"expected a checkpoint path, a TrainResult or a Pretrained, got {type(model_or_checkpoint).__name__}")


def _data(data_dir):
    from altr.data import DataDir

    return data_dir if isinstance(data_dir, DataDir) else DataDir(data_dir)


def _table(pre: Pretrained, data, scans) -> FeatureTable:
    cfg = pre.config
    store = data.features(cfg.feature_source, cfg.feature_path or None)
    return FeatureTable(store, data.world, sorted(set(scans)), cfg.prefetch_mb)


def _geometry(pre: Pretrained, data) -> PathGeometry:
    """The view convention the run was trained with."""
    return PathGeometry(data.world, pre.config.view_frame, pre.config.move_input)


def evaluate_checkpoint(
    path, data_dir, split: str, *, seed: int = 0, max_instructions: int = 0,
    negatives: tuple[str, ...] = ("pr", "rw"), score: str | None = None, device: torch.device | str = "cpu",
) -> float:
    """ROC AUC on `split`: its positives against negatives of the kinds `negatives` (default
    PR and RW, the paper's protocol; the run's val counts for PR / RW, its n_ps for PS, its RW
    distance), mined with `seed`; `score` defaults to the run's score kind. With the run's
    val_seed and val_max_instructions this reproduces the run's own val_auc."""
    from altr.data import Vocab

    pre = _pretrained(path, device)
    data = _data(data_dir)
    cfg = pre.config
    unknown = set(negatives) - set(NEGATIVE_KINDS)
    if unknown or not negatives:
        raise ValueError(f"negatives must be a non-empty subset of {', '.join(NEGATIVE_KINDS)}; got {negatives}")
    groups = validation_groups(data, split, Vocab(pre.vocab_tokens), n_pr=cfg.val_n_pr if "pr" in negatives else 0,
                               n_rw=cfg.val_n_rw if "rw" in negatives else 0, n_ps=cfg.n_ps if "ps" in negatives else 0,
                               min_distance=cfg.min_distance, seed=seed, max_instructions=max_instructions,
                               max_tokens=cfg.max_tokens, threads=cfg.mine_threads)
    table = _table(pre, data, {g.scan for g in groups})
    with torch_threads(cfg.threads):
        scores, labels, _ = score_groups(pre.model, groups, table, score or pre.score_kind, device,
                                         _geometry(pre, data))
    return roc_auc(scores, labels)


def score_pairs(
    model_or_checkpoint, data_dir, pairs: Sequence[tuple[str, Sequence[str], str]], *,
    score: str | None = None, device: torch.device | str = "cpu",
) -> np.ndarray:
    """Scores of (scan, path, instruction text) pairs, higher = better aligned (float64, one
    per pair, in order)."""
    from altr.data import Vocab

    pre = _pretrained(model_or_checkpoint, device)
    data = _data(data_dir)
    vocab = Vocab(pre.vocab_tokens)
    groups = [Group(key=str(i), scan=scan, token_ids=tuple(vocab.encode(text, max_len=pre.config.max_tokens)),
                    paths=(tuple(path),), kinds=(POSITIVE,)) for i, (scan, path, text) in enumerate(pairs)]
    if not groups:
        return np.zeros(0)
    table = _table(pre, data, {g.scan for g in groups})
    with torch_threads(pre.config.threads):
        scores, _, _ = score_groups(pre.model, groups, table, score or pre.score_kind, device,
                                    _geometry(pre, data))
    return scores.astype(np.float64)


@torch.no_grad()
def alignment_matrix(model_or_checkpoint, data_dir, split: str, index: int, *, device: torch.device | str = "cpu"):
    """Eq. 7's A for instruction `index` of `split` and its reference path: (A [n_tokens,
    n_steps] float64, the tokens the model read (incl. <UNK> and the final <EOS>), the path's
    viewpoints)."""
    from altr.data import Vocab

    pre = _pretrained(model_or_checkpoint, device)
    data = _data(data_dir)
    instructions = data.instructions(split)
    if not 0 <= index < len(instructions):
        raise IndexError(f"instruction index {index} outside 0..{len(instructions) - 1} of split {split!r}")
    ins = instructions[index]
    vocab = Vocab(pre.vocab_tokens)
    ids = vocab.encode(ins.text, max_len=pre.config.max_tokens)
    group = Group(key=ins.instr_id, scan=ins.scan, token_ids=tuple(ids), paths=(tuple(ins.path),), kinds=(POSITIVE,),
                  heading=ins.heading)
    batch = collate([group], _table(pre, data, [ins.scan]), _geometry(pre, data)).to(device)
    model = pre.model.eval()
    visual, _, _ = model.visual(batch.features, batch.step_mask, batch.orientations, batch.moves)
    text, token_mask = model.language(batch.tokens, batch.lengths)
    A = model.alignment(text, token_mask, visual, batch.pair_instr)[0]
    return A.double().cpu().numpy(), [vocab.tokens[i] for i in ids], list(ins.path)
