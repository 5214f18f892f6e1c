"""Scoring instruction-path pairs with a two-tower model, and the validation protocol of the
paper: each positive of a split against its PR and RW negatives (no PS: too easy), negatives
mined once with a fixed seed, metric ROC AUC over all pairs of the split."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from altr.data.features.table import FeatureTable
from altr.models import TwoTowerModel
from altr.pretrain.batches import Group, collate, mine_groups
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


@dataclass
class ScoredPairs:
    """Every pair of some groups, in group order (a group's pairs are contiguous)."""

    scores: np.ndarray  # (P,) float
    labels: np.ndarray  # (P,) 1 = positive
    kinds: list[str]  # (P,) "pos" / "ps" / "pr" / "rw"
    group_sizes: list[int]  # pairs per group
    interaction_shares: list[float] = field(default_factory=list)  # of each positive's A (CMA only)


@torch.no_grad()
def score_group_pairs(
    model: TwoTowerModel, groups: Sequence[Group], table: FeatureTable, kind: str,
    device: torch.device | str, geometry=None, *, batch_groups: int = EVAL_GROUPS_PER_BATCH,
    interaction: bool = False,
) -> ScoredPairs:
    """Score every pair of `groups`. kind "cma": the CMA pair logit (scale * Eq. 9 + bias);
    "nvs": the NVS-derived path score. `geometry` (altr.data.orientation.PathGeometry) gives
    the orientation inputs of the model's view convention. `interaction`: also the
    interaction share of A (altr.pretrain.diagnostics) of every positive pair (CMA only)."""
    from altr.pretrain.metrics import interaction_share

    if kind not in ("cma", "nvs"):
        raise ValueError(f"score kind must be 'cma' or 'nvs', got {kind!r}")
    was_training = model.training
    model.eval()
    scores, labels, kinds, shares = [], [], [], []
    try:
        for start in range(0, len(groups), batch_groups):
            batch = collate(groups[start : start + batch_groups], table, geometry).to(device)
            out = model(*batch.model_inputs(), cma=kind == "cma", nvs=kind == "nvs")
            s = out["cma_logits"] if kind == "cma" else out["nvs_path_scores"]
            scores.append(s.float().cpu().numpy())
            labels.append(batch.labels.cpu().numpy())
            kinds.extend(batch.kinds)
            if interaction and kind == "cma":
                A = out["alignment"].double().cpu().numpy()
                n_tokens, n_steps = batch.lengths.cpu().numpy(), batch.step_mask.sum(1).cpu().numpy()
                for p in torch.nonzero(batch.labels == 1).flatten().tolist():
                    b = int(batch.pair_instr[p])
                    cell = A[p, : n_tokens[b], : n_steps[p]]
                    if min(cell.shape) >= 2:
                        shares.append(interaction_share(cell))
    finally:
        model.train(was_training)
    return ScoredPairs(np.concatenate(scores), np.concatenate(labels), kinds, [len(g.paths) for g in groups],
                       shares)


def score_groups(
    model: TwoTowerModel, groups: Sequence[Group], table: FeatureTable, kind: str,
    device: torch.device | str, geometry=None, batch_groups: int = EVAL_GROUPS_PER_BATCH,
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Scores, labels and kinds of every pair of `groups`, in group order."""
    scored = score_group_pairs(model, groups, table, kind, device, geometry, batch_groups=batch_groups)
    return scored.scores, scored.labels, scored.kinds


def auc_of_groups(model, groups, table, kind, device, geometry=None) -> float:
    """The headline AUC: positives against their PR and RW negatives (PS ones, which the
    validation groups may hold for the diagnostics, are left out)."""
    from altr.pretrain.metrics import HEADLINE_KINDS, pooled_auc

    scores, labels, kinds = score_groups(model, groups, table, kind, device, geometry)
    return pooled_auc(scores, labels, kinds, HEADLINE_KINDS)
