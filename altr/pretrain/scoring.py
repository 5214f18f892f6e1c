"""Scoring instruction-path pairs with a two-tower model, and the validation protocol of the
paper: each positive of a split against its PR and RW negatives (no PS: too easy), negatives
mined once with a fixed seed, metric ROC AUC over all pairs of the split."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from altr.data.features.table import FeatureTable
from altr.models import TwoTowerModel
from altr.pretrain.batches import Group, collate, mine_groups
from altr.pretrain.metrics import roc_auc
from altr.training.threads import torch_threads  # noqa: F401  (re-exported for evaluate.py)

EVAL_GROUPS_PER_BATCH = 32


def encode_instructions(vocab, instructions: Sequence, max_tokens: int) -> list[list[int]]:
    return [vocab.encode(ins.text, max_len=max_tokens) for ins in instructions]


def validation_groups(
    data, split: str, vocab, *, n_pr: int = 3, n_rw: int = 3, n_ps: int = 0, min_distance: float = 5.0,
    seed: int = 0, max_instructions: int = 0, max_tokens: int = 80, threads: int | None = 1,
) -> list[Group]:
    """The positives of `split` (first `max_instructions` if > 0) with their negatives: PR and
    RW by default (the paper's protocol); PS ones (other paths of the split in the same scan)
    only when `n_ps` > 0."""
    instructions = data.instructions(split)
    if max_instructions:
        instructions = instructions[:max_instructions]
    if not instructions:
        raise ValueError(f"split {split!r} of {data} has no instructions")
    if any(len(ins.path) < 2 for ins in instructions):
        raise ValueError(f"split {split!r} has paths of fewer than 2 viewpoints (test split?): it cannot be scored")
    ids = encode_instructions(vocab, instructions, max_tokens)
    counts = {"ps": n_ps, "rw": n_rw, "pr": n_pr}
    return mine_groups(data.world, instructions, ids, counts, min_distance=min_distance, seed=seed, threads=threads)


@torch.no_grad()
def score_groups(
    model: TwoTowerModel, groups: Sequence[Group], table: FeatureTable, kind: str,
    device: torch.device | str, batch_groups: int = EVAL_GROUPS_PER_BATCH,
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Scores, labels and kinds of every pair of `groups`, in group order. kind "cma": the
    CMA pair logit (scale * Eq. 9 + bias); "nvs": the NVS-derived path score."""
    if kind not in ("cma", "nvs"):
        raise ValueError(f"score kind must be 'cma' or 'nvs', got {kind!r}")
    was_training = model.training
    model.eval()
    scores, labels, kinds = [], [], []
    try:
        for start in range(0, len(groups), batch_groups):
            batch = collate(groups[start : start + batch_groups], table).to(device)
            out = model(batch.tokens, batch.lengths, batch.features, batch.step_mask, batch.pair_instr,
                        batch.candidates, batch.same_view, cma=kind == "cma", nvs=kind == "nvs")
            s = out["cma_logits"] if kind == "cma" else out["nvs_path_scores"]
            scores.append(s.float().cpu().numpy())
            labels.append(batch.labels.cpu().numpy())
            kinds.extend(batch.kinds)
    finally:
        model.train(was_training)
    return np.concatenate(scores), np.concatenate(labels), kinds


def auc_of_groups(model, groups, table, kind, device) -> float:
    scores, labels, _ = score_groups(model, groups, table, kind, device)
    return roc_auc(scores, labels)
