"""Word vectors for a vocabulary, from either of the two formats users have:

- GloVe text (`glove.*.txt`: `word v1 ... vD` per line), streamed and restricted to the
  vocabulary, so the 5 GB glove.840B.300d.txt is never held in memory;
- a `.npy` matrix with a vocabulary file beside it (`<name>_glove.npy` + `<name>_vocab.txt`
  in the SAME folder, as in the R2R data). Its row order is not that of R2R/*_vocab.txt, so
  rows are mapped by token, never by position.

Tokens the source lacks get a seeded random row (normal, scaled to the spread of the found
rows) and are counted, so callers can report how many were made up.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from altr.data.vocab import Vocab


def _npy_vocab_path(npy_path: Path) -> Path:
    """`train_glove.npy` -> `train_vocab.txt` in the same folder."""
    stem = npy_path.name[: -len(".npy")]
    prefix = stem[: -len("_glove")] if stem.endswith("_glove") else stem
    return npy_path.with_name(f"{prefix}_vocab.txt")


def read_npy_vectors(npy_path: Path) -> dict[str, np.ndarray]:
    """token -> row of a `.npy` + vocab pair; the row count must equal the vocab size."""
    npy_path = Path(npy_path)
    vocab_path = _npy_vocab_path(npy_path)
    if not npy_path.is_file():
        raise FileNotFoundError(f"{npy_path}: word-vector file not found")
    if not vocab_path.is_file():
        raise FileNotFoundError(f"{vocab_path}: vocabulary file for {npy_path.name} not found")
    matrix = np.load(npy_path, allow_pickle=False)
    tokens = vocab_path.read_text(encoding="utf-8").splitlines()
    if matrix.ndim != 2 or matrix.shape[0] != len(tokens):
        raise ValueError(
            f"{npy_path}: shape {matrix.shape} does not match {len(tokens)} tokens in {vocab_path.name}"
        )
    if not np.isfinite(matrix).all():
        bad = int(np.flatnonzero(~np.isfinite(matrix).all(axis=1))[0])
        raise ValueError(f"{npy_path}: row {bad} ({tokens[bad]!r}) is not finite")
    out: dict[str, np.ndarray] = {}
    for i, token in enumerate(tokens):
        out.setdefault(token, matrix[i].astype(np.float32))
    return out


def _glove_lines(path: Path) -> Iterator[tuple[int, str]]:
    with path.open("r", encoding="utf-8", errors="strict") as handle:
        yield from enumerate(handle, start=1)


def read_glove_text(path: Path, wanted: set[str], dim: int) -> dict[str, np.ndarray]:
    """token -> vector for the tokens in `wanted`. A line is `word v1 .. vdim`; the word is
    everything before the last `dim` fields (a few glove.840B words contain spaces)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: GloVe file not found")
    out: dict[str, np.ndarray] = {}
    for lineno, line in _glove_lines(path):
        parts = line.rstrip("\n").rstrip(" ").split(" ")
        if len(parts) < dim + 1:
            if not line.strip():
                continue
            raise ValueError(f"{path}: line {lineno} has {len(parts) - 1} values, expected {dim}")
        word = " ".join(parts[:-dim])
        if word not in wanted or word in out:
            continue
        try:
            vector = np.array(parts[-dim:], dtype=np.float32)
        except ValueError:
            raise ValueError(f"{path}: line {lineno} ({word!r}) has a non-numeric value") from None
        if not np.isfinite(vector).all():
            raise ValueError(f"{path}: line {lineno} ({word!r}) is not finite")
        out[word] = vector
    return out


def load_word_vectors(
    source: Path, vocab: Vocab, dim: int = 300, seed: int = 0
) -> tuple[np.ndarray, int]:
    """(len(vocab), dim) float32 rows aligned with `vocab`, and the number of tokens the source
    lacked (given seeded random rows). `source` is a `.txt` GloVe file or a `.npy` whose vocab
    file sits beside it."""
    source = Path(source)
    if source.suffix == ".npy":
        found = read_npy_vectors(source)
    elif source.suffix == ".txt":
        found = read_glove_text(source, set(vocab.tokens), dim)
    else:
        raise ValueError(f"{source}: word vectors must be a GloVe .txt or a .npy + vocab pair")
    some = next(iter(found.values()), None)
    if some is not None and some.shape != (dim,):
        raise ValueError(f"{source}: vectors have dimension {some.shape[0]}, expected {dim}")
    out = np.zeros((len(vocab), dim), dtype=np.float32)
    missing = [i for i, token in enumerate(vocab.tokens) if token not in found]
    for i, token in enumerate(vocab.tokens):
        if token in found:
            out[i] = found[token]
    if missing:
        present = np.array(
            [i for i in range(len(vocab)) if vocab.tokens[i] in found], dtype=np.int64
        )
        scale = float(out[present].std()) if present.size else 0.1
        rng = np.random.default_rng(seed)
        out[missing] = rng.normal(0.0, scale, size=(len(missing), dim)).astype(np.float32)
    return out, len(missing)


def find_word_vector_sources(folder: Path) -> list[Path]:
    """Candidate sources in a data directory's glove/ folder: GloVe text files first, then
    `.npy` files that have their vocab file beside them (sorted by name)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    texts = sorted(folder.glob("glove*.txt"))
    arrays = [p for p in sorted(folder.glob("*.npy")) if _npy_vocab_path(p).is_file()]
    return texts + arrays


def vocab_coverage(source: Path, vocab: Vocab) -> int:
    """How many tokens of `vocab` a `.npy` source holds (used to pick the best-matching pair)."""
    tokens = set(_npy_vocab_path(Path(source)).read_text(encoding="utf-8").splitlines())
    return sum(1 for t in vocab.tokens if t in tokens)
