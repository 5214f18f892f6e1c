"""What the speaker reads about a batch of paths, gathered the way pre-training and the agents
gather it: the (36, D) views of each viewpoint from an `altr.data.FeatureTable`, and the view
orientations and move inputs of `altr.data.orientation.PathGeometry` (views relative to the
arrival heading, the R2R item's `heading` at t = 0; the move input of the next move, STOP at
the last viewpoint). Plus the target word ids of instructions."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import torch
from torch import Tensor

from altr.data.features.table import FeatureTable
from altr.data.orientation import MOVE_DIM, N_VIEWS, PathGeometry
from altr.data.vocab import Vocab


class PathLike(Protocol):
    """An R2R path: `altr.data.Instruction`, `PathRecord` or a sampled path."""

    @property
    def scan(self) -> str: ...
    @property
    def path(self) -> list[str]: ...
    @property
    def heading(self) -> float: ...


@dataclass
class PathBatch:
    features: Tensor  # (B, L, 36, D)
    orientations: Tensor  # (B, L, 36, 4)
    moves: Tensor  # (B, L, 4)
    step_mask: Tensor  # (B, L) bool

    def to(self, device: torch.device | str) -> PathBatch:
        return PathBatch(self.features.to(device), self.orientations.to(device), self.moves.to(device),
                         self.step_mask.to(device))

    def inputs(self) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """The positional arguments of Speaker.encode (and the first four of forward)."""
        return self.features, self.orientations, self.moves, self.step_mask


def path_batch(items: Sequence[PathLike], table: FeatureTable, geometry: PathGeometry) -> PathBatch:
    if not items:
        raise ValueError("path_batch: empty batch")
    length = max(len(item.path) for item in items)
    orient = np.zeros((len(items), length, N_VIEWS, 4), dtype=np.float32)
    moves = np.zeros((len(items), length, MOVE_DIM), dtype=np.float32)
    for b, item in enumerate(items):
        if not item.path:
            raise ValueError(f"path_batch: item {b} of scan {item.scan!r} has an empty path")
        views, steps = geometry.inputs(item.scan, item.path, float(item.heading))
        orient[b, : len(item.path)] = views
        moves[b, : len(item.path)] = steps
    mask = np.arange(length)[None, :] < np.array([len(item.path) for item in items])[:, None]
    features = table.gather([item.scan for item in items], [item.path for item in items], length)
    return PathBatch(torch.from_numpy(features), torch.from_numpy(orient), torch.from_numpy(moves),
                     torch.from_numpy(mask))


def target_ids(vocab: Vocab, texts: Sequence[str], max_tokens: int) -> Tensor:
    """(B, n) word ids of each text followed by <EOS> (at most `max_tokens`), padded with <PAD>."""
    rows = [vocab.encode(text, max_tokens) for text in texts]
    out = torch.full((len(rows), max(len(r) for r in rows)), vocab.pad_id, dtype=torch.int64)
    for b, row in enumerate(rows):
        out[b, : len(row)] = torch.as_tensor(row)
    return out
