"""`DataDir`: one API over a directory in the R2R layout, real or generated.

    root/connectivity/<scan>_connectivity.json   navigation graphs (altr_core.load_world)
    root/R2R/R2R_<split>.json, train_vocab.txt   paths, instructions, vocabulary
    root/glove/                                  word vectors (GloVe .txt or .npy + vocab)
    root/REVERIE/BBox/, root/regions/            object annotations, room labels ("objects")

Everything is read lazily and cached on the instance, so `DataDir(root)` itself is free.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from altr.data.glove import find_word_vector_sources, load_word_vectors, vocab_coverage
from altr.data.records import Instruction, PathRecord, load_split_file, to_instructions
from altr.data.vocab import Vocab

if TYPE_CHECKING:
    import altr_core
    from altr.data.features.store import FeatureStore

WORLD_SIZES = ("smoke", "default", "large")
# The folders of the layout above, the only ones a run reads: a file elsewhere under the root
# (a README, the official agents' outputs) is no input of a run.
RUN_INPUT_FOLDERS = ("connectivity", "R2R", "glove", "regions", "REVERIE")


class DataDir:
    def __init__(self, root: Path | str):
        self.root = Path(root).expanduser().resolve()
        if not self.root.is_dir():
            raise FileNotFoundError(f"{self.root}: data directory not found")
        self._splits: dict[str, list[PathRecord]] = {}

    def __repr__(self) -> str:
        return f"DataDir({str(self.root)!r})"

    @property
    def r2r_dir(self) -> Path:
        return self.root / "R2R"

    @property
    def connectivity_dir(self) -> Path:
        return self.root / "connectivity"

    @cached_property
    def world(self) -> altr_core.World:
        import altr_core

        if not self.connectivity_dir.is_dir():
            raise FileNotFoundError(f"{self.connectivity_dir}: connectivity graphs not found")
        return altr_core.load_world(self.connectivity_dir)

    def input_files_fingerprint(self) -> str:
        """16 hex digits over the path (relative to the root), size and modification time of
        every file in the folders a run reads: an input file edited, added or removed changes
        it, as it changes the feature caches' keys (`features.store.file_fingerprint`), and a
        data directory moved with its times kept does not. Stat calls only, no reading: about
        0.2 s for the real data's 10,670 input files, and a 5 GB GloVe file costs what a small one does."""
        listing = []
        for folder in RUN_INPUT_FOLDERS:
            for dirpath, dirnames, filenames in os.walk(self.root / folder):
                dirnames.sort()
                for name in sorted(filenames):
                    path = Path(dirpath) / name
                    stat = path.stat()
                    listing.append(f"{path.relative_to(self.root).as_posix()}|{stat.st_size}|{stat.st_mtime_ns}")
        return hashlib.sha256("\n".join(listing).encode()).hexdigest()[:16]

    def split_names(self) -> list[str]:
        """Splits present as R2R/R2R_<name>.json, sorted."""
        return sorted(p.name[len("R2R_") : -len(".json")] for p in self.r2r_dir.glob("R2R_*.json"))

    def split_path(self, name: str) -> Path:
        return self.r2r_dir / f"R2R_{name}.json"

    def split(self, name: str) -> list[PathRecord]:
        """The path records of R2R/R2R_<name>.json (validated; cached)."""
        if name not in self._splits:
            path = self.split_path(name)
            if not path.is_file():
                raise FileNotFoundError(
                    f"{path}: split {name!r} not found (present: {self.split_names()})"
                )
            self._splits[name] = load_split_file(path)
        return self._splits[name]

    def instructions(self, name: str) -> list[Instruction]:
        return to_instructions(self.split(name))

    def scans(self, name: str) -> set[str]:
        return {record.scan for record in self.split(name)}

    def vocab(self, name: str = "train", min_count: int = 5) -> Vocab:
        """R2R/<name>_vocab.txt if present, else rebuilt from the split(s) (name "trainval"
        means train + val_seen + val_unseen, as in the baseline: 1,082 tokens)."""
        path = self.r2r_dir / f"{name}_vocab.txt"
        if path.is_file():
            return Vocab.load(path)
        splits = ["train", "val_seen", "val_unseen"] if name == "trainval" else [name]
        return Vocab.build(
            (text for s in splits for r in self.split(s) for text in r.instructions), min_count
        )

    def word_vectors(
        self, vocab: Vocab, dim: int = 300, path: Path | str | None = None, seed: int = 0
    ) -> tuple[np.ndarray, int]:
        """(len(vocab), dim) float32 and the number of vocab tokens the source lacked (seeded
        random rows). `path` None: a glove*.txt in root/glove if any, else the .npy + vocab pair
        there that covers most of `vocab` (ties: first by name)."""
        if path is None:
            sources = find_word_vector_sources(self.root / "glove")
            if not sources:
                raise FileNotFoundError(
                    f"{self.root / 'glove'}: no word vectors (glove*.txt or <name>_glove.npy + <name>_vocab.txt)"
                )
            texts = [s for s in sources if s.suffix == ".txt"]
            path = (
                texts[0]
                if texts
                else max(sources, key=lambda s: (vocab_coverage(s, vocab), -sources.index(s)))
            )
        return load_word_vectors(Path(path), vocab, dim=dim, seed=seed)

    def features(
        self,
        source: str = "objects",
        path: Path | str | None = None,
        progress: bool = False,
        **options: Any,
    ) -> FeatureStore:
        """A FeatureStore (built into the cache on first use); see altr.data.features."""
        from altr.data.features.registry import open_features

        return open_features(self, source, path, progress=progress, **options)


def embedded_data_dir(size: str = "default", seed: int = 0) -> Path:
    """The generated world `cache_dir()/worlds/<size>-seed<seed>-<generator fingerprint>`,
    generated once: written to a temporary folder beside it and renamed into place, so
    concurrent callers and crashes never see a half-written world, and a changed generator
    never reuses a stale one."""
    from altr.data.generate import generate_world, generator_fingerprint
    from altr.paths import cache_dir

    if size not in WORLD_SIZES:
        raise ValueError(f"size must be one of {WORLD_SIZES}, got {size!r}")
    target = cache_dir() / "worlds" / f"{size}-seed{seed}-{generator_fingerprint()}"
    if target.is_dir():
        return target

    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        generate_world(tmp, size, seed)
        try:
            os.rename(tmp, target)
        except OSError:
            if not target.is_dir():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return target
