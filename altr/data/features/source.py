"""What a feature source reads from a data directory: the part of `altr.data.DataDir` the
builders use, as a protocol, so the feature modules do not import the data layer that opens
them (DataDir.features -> registry -> builder)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from altr.data.records import PathRecord
from altr.data.vocab import Vocab

if TYPE_CHECKING:
    import altr_core


class DataSource(Protocol):
    root: Path

    @property
    def connectivity_dir(self) -> Path: ...

    @property
    def world(self) -> altr_core.World: ...

    def split_path(self, name: str) -> Path: ...

    def split(self, name: str) -> list[PathRecord]: ...

    def vocab(self, name: str = "train", min_count: int = 5) -> Vocab: ...

    def word_vectors(self, vocab: Vocab, dim: int = 300, path: Path | str | None = None,
                     seed: int = 0) -> tuple[np.ndarray, int]: ...
