"""The ResNet-152 TSV format of the R2R baseline (`ResNet-152-imagenet.tsv`, ~3 GB): tab
separated, no header, fields scanId, viewpointId, image_w, image_h, vfov, features, where
features is base64 float32 of shape (36, D) (D = 2048 for ResNet-152) in the 36-view order.

`convert_tsv` streams it row by row into the memory-mapped cache of `store.py`: it counts the
lines first (a byte scan, no parsing) to size the array, then decodes one row at a time, so
the whole file is never in memory. Every row is checked (field count, base64, size, finite
values, duplicates) and a bad one is an error naming the line, scan and viewpoint.
"""

from __future__ import annotations

import base64
import binascii
import csv
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

import numpy as np

from altr.data.features.store import CacheWriter, MemmapFeatureStore
from altr.data.orientation import N_VIEWS

FIELDS = ("scanId", "viewpointId", "image_w", "image_h", "vfov", "features")


def _raise_field_size_limit() -> None:
    """One features field is ~400 KB of base64, far above csv's default 128 KB limit."""
    limit = sys.maxsize
    while True:
        try:
            csv.field_size_limit(limit)
            return
        except OverflowError:  # C long is 32 bits on some platforms
            limit //= 2


def count_lines(path: Path, chunk: int = 1 << 24) -> int:
    """Number of lines (a last line without a newline counts too)."""
    n = 0
    last = b"\n"
    with Path(path).open("rb") as handle:
        while block := handle.read(chunk):
            n += block.count(b"\n")
            last = block[-1:]
    return n + (last != b"\n")


def decode_features(encoded: str, where: str, dim: int | None) -> np.ndarray:
    """(36, D) float32 from one base64 field; `dim` None infers D from the byte count."""
    try:
        raw = base64.b64decode(encoded, validate=True)
    except (binascii.Error, ValueError) as err:
        raise ValueError(
            f"{where}: features field is not valid base64 (truncated record?): {err}"
        ) from None
    if len(raw) % 4:
        raise ValueError(
            f"{where}: features field holds {len(raw)} bytes, not a whole number of float32"
        )
    values = np.frombuffer(raw, dtype=np.float32)
    if dim is None:
        if values.size == 0 or values.size % N_VIEWS:
            raise ValueError(f"{where}: {values.size} floats do not form ({N_VIEWS}, D) features")
        dim = values.size // N_VIEWS
    if values.size != N_VIEWS * dim:
        raise ValueError(
            f"{where}: wrong feature shape: {values.size} floats, expected ({N_VIEWS}, {dim}) = {N_VIEWS * dim} (truncated record?)"
        )
    features = values.reshape(N_VIEWS, dim)
    if not np.isfinite(features).all():
        view = int(np.flatnonzero(~np.isfinite(features).all(axis=1))[0])
        raise ValueError(f"{where}: non-finite feature value (NaN or inf) in view {view}")
    return features


def encode_features(features: np.ndarray) -> str:
    """The base64 field for a (36, D) array (used to write TSV files in the baseline format)."""
    array = np.ascontiguousarray(features, dtype=np.float32)
    if array.ndim != 2 or array.shape[0] != N_VIEWS:
        raise ValueError(f"features must have shape ({N_VIEWS}, D), got {array.shape}")
    return base64.b64encode(array.tobytes()).decode("ascii")


def write_tsv(
    path: Path,
    rows: dict[tuple[str, str], np.ndarray],
    image_w: int = 640,
    image_h: int = 480,
    vfov: int = 60,
) -> None:
    """Write features in the baseline TSV format."""
    with Path(path).open("w", newline="", encoding="ascii") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        for (scan, viewpoint), features in rows.items():
            writer.writerow([scan, viewpoint, image_w, image_h, vfov, encode_features(features)])


def _records(path: Path, handle: TextIO) -> Iterator[tuple[int, list[str]]]:
    """(line number, fields) of each row. The file is decoded with surrogateescape so a byte
    that is not UTF-8 reaches the row it belongs to and is reported there (strict decoding
    fails in the middle of a buffered chunk, at no particular line)."""
    reader = csv.reader(handle, delimiter="\t")
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as err:
            raise ValueError(f"{path}: line {reader.line_num}: not a TSV record ({err})") from None
        # the base64 features field is checked by decode_features (ASCII only)
        for i, value in enumerate(row[: len(FIELDS) - 1]):
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                raise ValueError(
                    f"{path}: line {reader.line_num}: field {i + 1} is not UTF-8 text"
                ) from None
        yield reader.line_num, row


def convert_tsv(path: Path, final: Path, progress: bool = False) -> MemmapFeatureStore:
    """Convert a TSV file into the cache folder `final`, validating every row."""
    from tqdm import tqdm

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: TSV feature file not found")
    _raise_field_size_limit()
    n_lines = count_lines(path)
    if n_lines == 0:
        raise ValueError(f"{path}: empty TSV feature file")
    keys: list[tuple[str, str]] = []
    seen: dict[tuple[str, str], int] = {}
    dim: int | None = None
    with (
        CacheWriter(final, source="tsv") as writer,
        path.open("r", newline="", encoding="utf-8", errors="surrogateescape") as handle,
    ):
        bar = tqdm(total=n_lines, unit="row", desc=f"converting {path.name}", disable=not progress)
        array = None
        for lineno, row in _records(path, handle):
            bar.update(1)
            if not row:
                continue
            where = f"{path}: line {lineno}"
            if len(row) != len(FIELDS):
                raise ValueError(
                    f"{where}: expected {len(FIELDS)} tab-separated fields {FIELDS}, got {len(row)} (truncated record?)"
                )
            scan, viewpoint = row[0], row[1]
            where = f"{where} (scan {scan!r} viewpoint {viewpoint!r})"
            for name, value in zip(FIELDS[2:5], row[2:5], strict=True):
                try:
                    float(value)
                except ValueError:
                    raise ValueError(
                        f"{where}: field {name} is not a number: {value[:40]!r}"
                    ) from None
            features = decode_features(row[5], where, dim)
            if array is None:
                dim = features.shape[1]
                array = writer.allocate(n_lines, dim)
            key = (scan, viewpoint)
            if key in seen:
                raise ValueError(f"{where}: duplicate record (first at line {seen[key]})")
            seen[key] = lineno
            array[len(keys)] = features
            keys.append(key)
        bar.close()
        if array is None:
            raise ValueError(f"{path}: no records")
        writer.shrink(len(keys))
        meta = {"input": str(path.resolve()), "rows": len(keys), "dim": dim}
        return writer.commit(keys, meta)
