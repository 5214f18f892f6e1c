"""What every trainer does to its inputs the same way: the order in which an epoch visits its
items and the batches it takes from them, and the visual encoder's feature normalisation
from the train scans' views."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def epoch_order(seed: int, epoch: int, n: int) -> np.ndarray:
    """The permutation of n items that epoch `epoch` visits, drawn from PCG64([seed, epoch])
    (a resumed run redraws the same one)."""
    return np.random.Generator(np.random.PCG64([seed, epoch])).permutation(n)


def feature_normalisation(table, world, scans, mode: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean, std) for VisualEncoder.set_feature_normalisation from the train scans' views:
    "per_dim" standardises each dimension; "global" divides every dimension by one scale,
    the root mean square of all entries (zero stays zero: an absent object is not shifted
    into a value, and a rare category is not blown up to tens of units); "none" = None."""
    if mode == "none":
        return None
    mean, std = table.statistics(world, scans)
    if mode == "per_dim":
        return mean, std
    rms = float(np.sqrt(np.mean(std**2 + mean**2)))
    return np.zeros_like(mean), np.full_like(std, rms if rms > 0 else 1.0)


def normalise_visual_features(visual, table, world, train_items: Iterable, mode: str) -> None:
    """Set `visual`'s (a VisualEncoder) feature normalisation from the views of the scans of
    `train_items` (anything with a `.scan`)."""
    norm = feature_normalisation(table, world, sorted({item.scan for item in train_items}), mode)
    if norm is not None:
        visual.set_feature_normalisation(*norm)


class EpochBatches:
    """A TrainingTask mixin that walks its `train_instr` in global batches of
    `cfg.batch_size` items, each epoch in its `epoch_order` (the last incomplete batch
    dropped), and hands this rank its shard; `epoch`, `next_batch` and `order` are the task's
    checkpointed position."""

    cfg: Any
    dist: Any
    train_instr: list
    epoch: int
    next_batch: int
    order: np.ndarray

    def _order(self) -> np.ndarray:
        return epoch_order(self.cfg.seed, self.epoch, len(self.train_instr))

    def _batch(self) -> list:
        per = self.cfg.batch_size
        chosen = self.dist.shard(self.order[self.next_batch * per : (self.next_batch + 1) * per])
        self.next_batch += 1
        if self.next_batch >= len(self.train_instr) // per:
            self.epoch, self.next_batch = self.epoch + 1, 0
            self.order = self._order()
        return [self.train_instr[i] for i in chosen]
