"""`FeatureTable`: the (36, D) views of the viewpoints of some scans, as the batching code of
every model reads them (pre-training pairs, agents' observations, the speaker's inputs)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import altr_core


class FeatureTable:
    """The (36, D) features of the viewpoints of some scans, loaded into one in-memory array
    when it fits in `prefetch_mb` (object features do), else read from the store per batch."""

    def __init__(self, store: Any, world: altr_core.World, scans: Sequence[str], prefetch_mb: float):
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
