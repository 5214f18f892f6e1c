"""Instruction-path pairs for the auxiliary tasks: mining the negatives of each positive and
collating B instructions (each with its positive path and its negatives) into padded tensors
(features gathered from an `altr.data.FeatureTable`).

A batch holds whole instruction groups, so the NVS loss can use the negatives of the same
instruction as its candidate set. Column 0 of `candidates` is always the positive.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import Tensor

from altr.data.features.table import FeatureTable
from altr.negative_kinds import NEGATIVE_KINDS

if TYPE_CHECKING:
    import altr_core

POSITIVE = "pos"


@dataclass(frozen=True)
class Group:
    """One instruction with its candidate paths: paths[0] is the positive."""

    key: str  # instr_id
    scan: str
    token_ids: tuple[int, ...]
    paths: tuple[tuple[str, ...], ...]
    kinds: tuple[str, ...]  # "pos", then "ps" / "rw" / "pr" per negative


def mine_groups(
    world: altr_core.World,
    instructions: Sequence,  # altr.data.Instruction-like: instr_id, scan, path, text
    token_ids: Sequence[Sequence[int]],
    counts: dict[str, int],
    *,
    min_distance: float,
    seed: int,
    threads: int | None,
) -> list[Group]:
    """Mine `counts` negatives per instruction (one positive per instruction, so the three
    instructions of a path get independent negatives) and group them with their positive.
    Kinds are in NEGATIVE_KINDS order (ps, rw, pr) within a group, each in the miner's order."""
    import altr_core

    positives = [(ins.scan, list(ins.path)) for ins in instructions]
    mined = altr_core.mine_negatives(
        world, positives, ps=counts.get("ps", 0), rw=counts.get("rw", 0), pr=counts.get("pr", 0),
        min_distance=min_distance, seed=seed, threads=threads,
    )
    negatives: list[list[tuple[str, tuple[str, ...]]]] = [[] for _ in positives]
    for index, kind, path in mined:
        negatives[index].append((kind, tuple(path)))
    order = {kind: i for i, kind in enumerate(NEGATIVE_KINDS)}
    groups = []
    for ins, ids, negs in zip(instructions, token_ids, negatives, strict=True):
        negs = sorted(negs, key=lambda kp: order[kp[0]])  # stable: keeps the miner's order
        groups.append(Group(
            key=ins.instr_id, scan=ins.scan, token_ids=tuple(ids),
            paths=(tuple(ins.path), *(p for _, p in negs)),
            kinds=(POSITIVE, *(k for k, _ in negs)),
        ))
    return groups


@dataclass
class PairBatch:
    tokens: Tensor  # (B, n) int64, padded with 0
    lengths: Tensor  # (B,)
    features: Tensor  # (P, L, 36, D)
    step_mask: Tensor  # (P, L) bool
    pair_instr: Tensor  # (P,) which instruction each pair belongs to
    labels: Tensor  # (P,) float, 1 for positives
    candidates: Tensor  # (B, C) pair index per instruction, column 0 positive, -1 padding
    same_view: Tensor  # (B, C, L) bool, candidate's viewpoint at step s == the positive's
    kinds: list[str]  # (P,) "pos" / "ps" / "rw" / "pr"

    @property
    def n_pairs(self) -> int:
        return int(self.labels.shape[0])

    def to(self, device: torch.device | str) -> PairBatch:
        return PairBatch(self.tokens.to(device), self.lengths.to(device), self.features.to(device),
                         self.step_mask.to(device), self.pair_instr.to(device), self.labels.to(device),
                         self.candidates.to(device), self.same_view.to(device), self.kinds)


def collate(groups: Sequence[Group], table: FeatureTable) -> PairBatch:
    """Pad B groups into one PairBatch (built in numpy: per-element tensor writes would cost
    thousands of small ops per batch)."""
    if not groups:
        raise ValueError("collate: empty batch")
    n = max(len(g.token_ids) for g in groups)
    tokens = np.zeros((len(groups), n), dtype=np.int64)
    for b, g in enumerate(groups):
        tokens[b, : len(g.token_ids)] = g.token_ids
    lengths = np.array([len(g.token_ids) for g in groups], dtype=np.int64)
    scans: list[str] = []
    paths: list[tuple[str, ...]] = []
    kinds: list[str] = []
    pair_instr: list[int] = []
    n_cand = max(len(g.paths) for g in groups)
    candidates = np.full((len(groups), n_cand), -1, dtype=np.int64)
    for b, g in enumerate(groups):
        for c, (path, kind) in enumerate(zip(g.paths, g.kinds, strict=True)):
            if not path:
                raise ValueError(f"instruction {g.key}: candidate {c} is an empty path")
            candidates[b, c] = len(paths)
            scans.append(g.scan)
            paths.append(path)
            kinds.append(kind)
            pair_instr.append(b)
    length = max(len(p) for p in paths)
    step_mask = np.arange(length)[None, :] < np.array([len(p) for p in paths])[:, None]
    same_view = np.zeros((len(groups), n_cand, length), dtype=bool)
    for b, g in enumerate(groups):
        positive = g.paths[0]
        for c, path in enumerate(g.paths):
            for s in range(min(len(path), len(positive))):
                same_view[b, c, s] = path[s] == positive[s]
    features = torch.from_numpy(table.gather(scans, paths, length))
    labels = torch.tensor([1.0 if k == POSITIVE else 0.0 for k in kinds])
    return PairBatch(torch.from_numpy(tokens), torch.from_numpy(lengths), features, torch.from_numpy(step_mask),
                     torch.tensor(pair_instr, dtype=torch.int64), labels, torch.from_numpy(candidates),
                     torch.from_numpy(same_view), kinds)
