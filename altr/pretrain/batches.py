"""Instruction-path pairs for the auxiliary tasks: mining the negatives of each positive,
holding the features of the scans in memory, and collating B instructions (each with its
positive path and its negatives) into padded tensors.

A batch holds whole instruction groups, so the NVS loss can use the negatives of the same
instruction as its candidate set. Column 0 of `candidates` is always the positive.

Orientation inputs follow the package's view convention (altr.data.orientation): at step t
the views are relative to the arrival heading, and the start heading of a path is the R2R
item's `heading`. A negative that starts where its positive starts (PR, RW from the start)
takes the positive's heading; one that starts elsewhere (PS, RW towards the goal) has no
R2R heading of its own, so it gets a heading drawn uniformly from a hash of (instruction,
path): R2R's start headings are uniform too, so the start heading tells nothing about
whether a path is a negative, and the same pair always gets the same heading.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import Tensor

from altr.data.orientation import MOVE_DIM, PathGeometry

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
    heading: float | None = None  # the positive's start heading (R2R `heading`); None = hashed

    def start_heading(self, path: Sequence[str]) -> float:
        """Start heading of one of the group's paths (see the module docstring)."""
        if self.heading is not None and path and path[0] == self.paths[0][0]:
            return float(self.heading)
        return hashed_heading(self.key, path)


def hashed_heading(key: str, path: Sequence[str]) -> float:
    """A heading in [0, 2 pi) that is a fixed function of (key, path)."""
    digest = hashlib.blake2b("\x1f".join([key, *path]).encode(), digest_size=8).digest()
    return 2.0 * math.pi * int.from_bytes(digest, "little") / 2.0**64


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
    Kinds are ordered ps, rw, pr within a group, each in the miner's order."""
    import altr_core

    positives = [(ins.scan, list(ins.path)) for ins in instructions]
    mined = altr_core.mine_negatives(
        world, positives, ps=counts.get("ps", 0), rw=counts.get("rw", 0), pr=counts.get("pr", 0),
        min_distance=min_distance, seed=seed, threads=threads,
    )
    negatives: list[list[tuple[str, tuple[str, ...]]]] = [[] for _ in positives]
    for index, kind, path in mined:
        negatives[index].append((kind, tuple(path)))
    order = {"ps": 0, "rw": 1, "pr": 2}
    groups = []
    for ins, ids, negs in zip(instructions, token_ids, negatives, strict=True):
        negs = sorted(negs, key=lambda kp: order[kp[0]])  # stable: keeps the miner's order
        groups.append(Group(
            key=ins.instr_id, scan=ins.scan, token_ids=tuple(ids),
            paths=(tuple(ins.path), *(p for _, p in negs)),
            kinds=(POSITIVE, *(k for k, _ in negs)),
            heading=float(ins.heading) if getattr(ins, "heading", None) is not None else None,
        ))
    return groups


class FeatureTable:
    """The (36, D) features of the viewpoints of some scans, loaded into one in-memory array
    when it fits in `prefetch_mb` (object features do), else read from the store per batch."""

    def __init__(self, store, world: altr_core.World, scans: Sequence[str], prefetch_mb: float):
        self.store = store
        self.dim = int(store.dim)
        keys = [(scan, vp) for scan in sorted(set(scans)) for vp in world.viewpoints(scan)]
        keys = [k for k in keys if k in store] if hasattr(store, "__contains__") else keys
        size_mb = len(keys) * 36 * self.dim * 4 / 2**20
        self.array: np.ndarray | None = None
        self.index: dict[tuple[str, str], int] = {}
        if size_mb <= prefetch_mb:
            self.array = np.zeros((len(keys) + 1, 36, self.dim), dtype=np.float32)  # row 0: padding
            for i, (scan, vp) in enumerate(keys, start=1):
                self.array[i] = store.get(scan, vp)
                self.index[(scan, vp)] = i
            if not np.isfinite(self.array).all():
                bad = [k for k, i in self.index.items() if not np.isfinite(self.array[i]).all()]
                raise ValueError(f"features of {bad[:3]} contain NaN or inf")

    def statistics(self, world: altr_core.World, scans: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Per-dimension mean and standard deviation over all views of the viewpoints of `scans`
        (float64 accumulation)."""
        total = np.zeros(self.dim)
        total_sq = np.zeros(self.dim)
        count = 0
        for scan in sorted(set(scans)):
            vps = [vp for vp in world.viewpoints(scan) if self.array is None or (scan, vp) in self.index]
            if not vps:
                continue
            rows = self.gather([scan], [vps], len(vps))[0].reshape(-1, self.dim).astype(np.float64)
            total += rows.sum(0)
            total_sq += (rows**2).sum(0)
            count += rows.shape[0]
        if count == 0:
            raise ValueError(f"no features for any viewpoint of scans {sorted(set(scans))[:5]}")
        mean = total / count
        return mean, np.sqrt(np.maximum(total_sq / count - mean**2, 0.0))

    def gather(self, scans: Sequence[str], paths: Sequence[Sequence[str]], length: int) -> np.ndarray:
        """(P, length, 36, D) features of the paths, zero-padded after each path's end."""
        out = np.zeros((len(paths), length, 36, self.dim), dtype=np.float32)
        for p, (scan, path) in enumerate(zip(scans, paths, strict=True)):
            if self.array is not None:
                try:
                    rows = [self.index[(scan, vp)] for vp in path]
                except KeyError as err:
                    raise KeyError(f"no features for viewpoint {err.args[0][1]!r} of scan {scan!r}") from None
                out[p, : len(path)] = self.array[rows]
            else:
                out[p, : len(path)] = self.store.get_many(scan, list(path))
        return out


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
    orientations: Tensor | None = None  # (P, L, 36, 4) view orientations; None = absolute
    moves: Tensor | None = None  # (P, L, 4) move inputs (altr.data.orientation)

    @property
    def n_pairs(self) -> int:
        return int(self.labels.shape[0])

    def to(self, device: torch.device | str) -> PairBatch:
        def move(t: Tensor | None) -> Tensor | None:
            return None if t is None else t.to(device)

        return PairBatch(self.tokens.to(device), self.lengths.to(device), self.features.to(device),
                         self.step_mask.to(device), self.pair_instr.to(device), self.labels.to(device),
                         self.candidates.to(device), self.same_view.to(device), self.kinds,
                         move(self.orientations), move(self.moves))

    def with_tokens(self, tokens: Tensor, lengths: Tensor) -> PairBatch:
        """The same paths read with other instructions (the language-free control)."""
        return PairBatch(tokens, lengths, self.features, self.step_mask, self.pair_instr, self.labels,
                         self.candidates, self.same_view, self.kinds, self.orientations, self.moves)

    def model_inputs(self) -> tuple:
        """The positional arguments of TwoTowerModel.forward."""
        return (self.tokens, self.lengths, self.features, self.step_mask, self.pair_instr,
                self.candidates, self.same_view, self.orientations, self.moves)


def collate(groups: Sequence[Group], table: FeatureTable, geometry: PathGeometry | None = None) -> PairBatch:
    """Pad B groups into one PairBatch (built in numpy: per-element tensor writes would cost
    thousands of small ops per batch). `geometry` gives the per-step orientation inputs of the
    view convention; None leaves them out (the model then uses absolute view orientations)."""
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
    orientations = moves = None
    if geometry is not None:
        orient = np.zeros((len(paths), length, 36, 4), dtype=np.float32)
        move = np.zeros((len(paths), length, MOVE_DIM), dtype=np.float32)
        for p, (b, path) in enumerate(zip(pair_instr, paths, strict=True)):
            views, steps = geometry.inputs(scans[p], path, groups[b].start_heading(path))
            orient[p, : len(path)] = views
            move[p, : len(path)] = steps
        orientations, moves = torch.from_numpy(orient), torch.from_numpy(move)
    return PairBatch(torch.from_numpy(tokens), torch.from_numpy(lengths), features, torch.from_numpy(step_mask),
                     torch.tensor(pair_instr, dtype=torch.int64), labels, torch.from_numpy(candidates),
                     torch.from_numpy(same_view), kinds, orientations, moves)
