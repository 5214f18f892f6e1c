"""The one feature interface, `(scan, viewpoint) -> float32 (36, D)`, and its memory-mapped
cache (features.npy + index.json in one folder).

Every source (TSV, HDF5, object annotations) is converted once into this cache and read back
through `np.load(mmap_mode="r")`, so a 3 GB store costs no memory until rows are touched, and
data-loader workers can share it after a fork (an open h5py handle cannot be shared so).
Conversion writes into a temporary folder and renames it into place, so a crash never leaves a
half-written cache that a later run would trust.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from altr.data.features.identity import FINGERPRINT_FORMAT, fingerprint
from altr.data.orientation import N_VIEWS
from altr.paths import cache_dir

CACHE_FORMAT = "altr-features/1"
INDEX_NAME = "index.json"
ARRAY_NAME = "features.npy"
DIGEST_NAME = "digest.txt"
FINGERPRINT_NAME = "fingerprint.json"


class FeatureStore(ABC):
    """Visual features per viewpoint: `get(scan, vp)` -> (36, dim) float32 in the view order of
    `altr.data.orientation`. An unknown (scan, viewpoint) raises KeyError naming both."""

    dim: int

    @abstractmethod
    def _row(self, scan: str, viewpoint: str) -> np.ndarray: ...

    @abstractmethod
    def keys(self) -> Iterator[tuple[str, str]]: ...

    @abstractmethod
    def __contains__(self, key: object) -> bool: ...

    @abstractmethod
    def __len__(self) -> int: ...

    def get(self, scan: str, viewpoint: str) -> np.ndarray:
        return self._row(scan, viewpoint)

    def get_many(self, scan: str, viewpoints: Sequence[str]) -> np.ndarray:
        """(len(viewpoints), 36, dim) float32."""
        if not viewpoints:
            return np.zeros((0, N_VIEWS, self.dim), dtype=np.float32)
        return np.stack([self._row(scan, vp) for vp in viewpoints])

    def identity(self) -> dict[str, Any]:
        """What a run records of the features it read: the source's name, a sha256 of every
        (scan, viewpoint) and its rows, and their fingerprint (altr.data.features.identity), so
        runs are compared only on the same features."""
        digest = hashlib.sha256()
        for scan, viewpoint in sorted(self.keys()):
            digest.update(f"{scan}/{viewpoint}".encode())
            digest.update(np.ascontiguousarray(self._row(scan, viewpoint), dtype=np.float32).tobytes())
        rows = (([key], self._row(*key)[None]) for key in sorted(self.keys()))
        return {"source": type(self).__name__, "digest": digest.hexdigest(), "word_source": "",
                "fingerprint": fingerprint(rows, self.dim)}


class MemmapFeatureStore(FeatureStore):
    """A converted cache folder: features.npy (N, 36, D) float32, opened memory-mapped, and
    index.json naming the (scan, viewpoint) of each row plus how the cache was built."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        index_path = self.folder / INDEX_NAME
        try:
            index = json.loads(index_path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise FileNotFoundError(f"{index_path}: feature cache index not found") from None
        except json.JSONDecodeError as err:
            raise ValueError(
                f"{index_path}: malformed JSON ({err.msg}); delete the folder to rebuild"
            ) from None
        if index.get("format") != CACHE_FORMAT:
            raise ValueError(
                f"{index_path}: format {index.get('format')!r}, expected {CACHE_FORMAT!r}"
            )
        self.meta: dict[str, Any] = index.get("meta", {})
        self.source: str = index["source"]
        self.array = np.load(self.folder / ARRAY_NAME, mmap_mode="r", allow_pickle=False)
        keys = index["keys"]
        if self.array.ndim != 3 or self.array.shape[:2] != (len(keys), N_VIEWS):
            raise ValueError(
                f"{self.folder / ARRAY_NAME}: shape {self.array.shape} does not match {len(keys)} keys x {N_VIEWS} views"
            )
        if self.array.dtype != np.float32:
            raise ValueError(
                f"{self.folder / ARRAY_NAME}: dtype {self.array.dtype}, expected float32"
            )
        self.dim = int(self.array.shape[2])
        self._index: dict[tuple[str, str], int] = {(s, v): i for i, (s, v) in enumerate(keys)}

    def content_digest(self) -> str:
        """sha256 of the keys and the feature array's bytes: the identity of the feature build a
        run read (two caches with the same digest are the same features, wherever and however
        they were built). Computed once and kept beside the cache."""
        path = self.folder / DIGEST_NAME
        if path.is_file():
            return path.read_text(encoding="utf-8").strip()
        digest = hashlib.sha256(json.dumps(sorted(self._index.items())).encode())
        for start in range(0, len(self.array), 1024):  # in chunks: the array is memory-mapped
            digest.update(np.ascontiguousarray(self.array[start : start + 1024]).tobytes())
        value = digest.hexdigest()
        tmp = path.with_suffix(".tmp")
        try:
            tmp.write_text(value, encoding="utf-8")
            tmp.replace(path)
        except OSError:
            pass  # a read-only cache: the digest is recomputed next time
        return value

    def fingerprint(self) -> dict[str, Any]:
        """altr.data.features.identity.fingerprint of the cache, computed once and kept beside it."""
        path = self.folder / FINGERPRINT_NAME
        if path.is_file():
            kept = json.loads(path.read_text(encoding="utf-8"))
            if kept.get("format") == FINGERPRINT_FORMAT:  # else made by an older rule: compute again
                return kept
        keys = sorted(self._index, key=self._index.__getitem__)
        chunks = ((keys[start : start + 1024], self.array[start : start + 1024])
                  for start in range(0, len(self.array), 1024))
        value = fingerprint(chunks, self.dim)
        tmp = path.with_suffix(".tmp")
        try:
            tmp.write_text(json.dumps(value), encoding="utf-8")
            tmp.replace(path)
        except OSError:
            pass  # a read-only cache: recomputed next time
        return value

    def identity(self) -> dict[str, Any]:
        """What a run records of the features it read (release.json's "features")."""
        return {"source": self.source, "digest": self.content_digest(),
                "word_source": str(self.meta.get("word_source", "")), "fingerprint": self.fingerprint()}

    def __repr__(self) -> str:
        return f"MemmapFeatureStore({self.source!r}, {len(self)} viewpoints, dim={self.dim}, {self.folder})"

    def _lookup(self, scan: str, viewpoint: str) -> int:
        try:
            return self._index[(scan, viewpoint)]
        except KeyError:
            raise KeyError(
                f"no {self.source} features for scan {scan!r} viewpoint {viewpoint!r} (cache {self.folder})"
            ) from None

    def _row(self, scan: str, viewpoint: str) -> np.ndarray:
        return np.array(self.array[self._lookup(scan, viewpoint)])

    def get_many(self, scan: str, viewpoints: Sequence[str]) -> np.ndarray:
        rows = [self._lookup(scan, vp) for vp in viewpoints]
        if not rows:
            return np.zeros((0, N_VIEWS, self.dim), dtype=np.float32)
        return np.asarray(self.array[rows])

    def keys(self) -> Iterator[tuple[str, str]]:
        return iter(self._index)

    def __contains__(self, key: object) -> bool:
        return key in self._index

    def __len__(self) -> int:
        return len(self._index)


def features_cache_root() -> Path:
    root = cache_dir() / "features"
    root.mkdir(parents=True, exist_ok=True)
    return root


def file_fingerprint(*paths: Path, extra: str = "") -> str:
    """Short digest of resolved paths, sizes and modification times (and `extra`, the build
    settings), so a changed input or setting gets a fresh cache instead of a stale one."""
    digest = hashlib.sha1(CACHE_FORMAT.encode())
    for path in paths:
        resolved = Path(path).resolve()
        stat = resolved.stat()
        digest.update(f"{resolved}|{stat.st_size}|{stat.st_mtime_ns}\n".encode())
    digest.update(extra.encode())
    return digest.hexdigest()[:16]


class CacheWriter:
    """Builds one cache folder: `allocate` the (N, 36, D) array, fill `array`, `commit`. Used
    as a context manager; on an exception the temporary folder is removed."""

    def __init__(self, final: Path, source: str):
        self.final = Path(final)
        self.source = source
        self.final.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.", dir=self.final.parent))
        self.array: np.memmap | None = None

    def allocate(self, n_rows: int, dim: int) -> np.ndarray:
        self.array = np.lib.format.open_memmap(
            self.tmp / ARRAY_NAME, mode="w+", dtype=np.float32, shape=(n_rows, N_VIEWS, dim)
        )
        return self.array

    def shrink(self, n_rows: int) -> np.ndarray:
        """Keep only the first n_rows (a source had fewer records than counted in advance)."""
        assert self.array is not None
        old = self.array
        if n_rows == old.shape[0]:
            return old
        array = np.lib.format.open_memmap(
            self.tmp / (ARRAY_NAME + ".part"),
            mode="w+",
            dtype=np.float32,
            shape=(n_rows, *old.shape[1:]),
        )
        array[:] = old[:n_rows]
        array.flush()
        del old
        self.array = None
        os.replace(self.tmp / (ARRAY_NAME + ".part"), self.tmp / ARRAY_NAME)
        self.array = np.load(self.tmp / ARRAY_NAME, mmap_mode="r+")
        return self.array

    def commit(
        self,
        keys: list[tuple[str, str]],
        meta: dict[str, Any],
        extra_files: dict[str, Any] | None = None,
    ) -> MemmapFeatureStore:
        assert self.array is not None, "allocate() was never called"
        if len(keys) != self.array.shape[0]:
            raise AssertionError(f"{len(keys)} keys for {self.array.shape[0]} rows")
        self.array.flush()
        self.array = None
        index = {
            "format": CACHE_FORMAT,
            "source": self.source,
            "keys": [list(k) for k in keys],
            "meta": meta,
        }
        (self.tmp / INDEX_NAME).write_text(json.dumps(index), encoding="utf-8")
        for name, content in (extra_files or {}).items():
            (self.tmp / name).write_text(json.dumps(content, indent=1), encoding="utf-8")
        try:
            os.rename(self.tmp, self.final)
        except OSError:
            if not (self.final / INDEX_NAME).is_file():
                raise
            shutil.rmtree(self.tmp, ignore_errors=True)  # another process built it first
        return MemmapFeatureStore(self.final)

    def __enter__(self) -> CacheWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.array = None
        if self.tmp.exists():
            shutil.rmtree(self.tmp, ignore_errors=True)
