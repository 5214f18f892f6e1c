"""Word vectors for a vocabulary, from either of the two formats users have:

- GloVe text (`glove.*.txt`: `word v1 ... vD` per line), streamed and restricted to the
  vocabulary, so the 5 GB glove.840B.300d.txt is never held in memory;
- a `.npy` matrix with a vocabulary file beside it (`<name>_glove.npy` + `<name>_vocab.txt`
  in the SAME folder, as in the R2R data). Its row order is not that of R2R/*_vocab.txt, so
  rows are mapped by token, never by position.

Tokens the source lacks get a seeded random row (normal, scaled to the spread of the found
rows) and are counted, so callers can report how many were made up. The specials are not
words and are never counted as missing: <PAD> is all zeros (it only fills padding, like the
model's padding_idx row); <UNK> and <EOS> take the source's row where it has one (the R2R
.npy pairs do) and a seeded random row otherwise (GloVe text never has them). A source that
holds none of the vocabulary's words is an error, not a table of random rows.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from altr.data.vocab import PAD, SPECIALS, Vocab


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
    """(line number, text) of each line; decoded line by line (not in buffered chunks) so a
    byte that is not UTF-8 is reported at its own line."""
    with path.open("rb") as handle:
        for lineno, raw in enumerate(handle, start=1):
            try:
                yield lineno, raw.decode("utf-8")
            except UnicodeDecodeError as err:
                raise ValueError(
                    f"{path}: line {lineno} is not UTF-8 text ({err.reason} at byte {err.start})"
                ) from None


def read_glove_text(path: Path, wanted: set[str], dim: int) -> dict[str, np.ndarray]:
    """token -> vector for the tokens in `wanted`. A line is `word v1 .. vdim`; the word is
    everything before the last `dim` fields (a few glove.840B words contain spaces). The first
    non-blank line must have exactly `dim` numeric values: that catches a wrong `dim` (which
    would otherwise glue numbers onto every word, match nothing and give all-random rows)
    without parsing the values of the millions of lines outside the vocabulary."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: GloVe file not found")
    out: dict[str, np.ndarray] = {}
    first = True
    for lineno, line in _glove_lines(path):
        if not line.strip():
            continue
        parts = line.rstrip("\r\n").rstrip(" ").split(" ")
        if len(parts) < dim + 1 or (first and len(parts) != dim + 1):
            raise ValueError(
                f"{path}: line {lineno} has {len(parts) - 1} values, expected {dim}"
            )
        word = " ".join(parts[:-dim])
        is_first, first = first, False
        if not is_first and (word not in wanted or word in out):
            continue
        try:
            vector = np.array(parts[-dim:], dtype=np.float32)
        except ValueError:
            raise ValueError(
                f"{path}: line {lineno} ({word!r}) has a non-numeric value"
            ) from None
        if not np.isfinite(vector).all():
            raise ValueError(f"{path}: line {lineno} ({word!r}) is not finite")
        if word in wanted and word not in out:
            out[word] = vector
    return out


def load_word_vectors(
    source: Path, vocab: Vocab, dim: int = 300, seed: int = 0
) -> tuple[np.ndarray, int]:
    """(len(vocab), dim) float32 rows aligned with `vocab`, and the number of vocabulary words
    the source lacked (given seeded random rows). The specials <PAD> <UNK> <EOS> are not
    counted: <PAD> is zero, <UNK> / <EOS> the source's row or else seeded random. `source` is
    a `.txt` GloVe file or a `.npy` whose vocab file sits beside it; a source with none of the
    vocabulary's words is a ValueError."""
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
    words = [i for i, token in enumerate(vocab.tokens) if token not in SPECIALS]
    present = [i for i in words if vocab.tokens[i] in found]
    if words and not present:
        raise ValueError(
            f"{source}: holds none of the {len(words)} vocabulary words (wrong file, or wrong dim?)"
        )
    out = np.zeros((len(vocab), dim), dtype=np.float32)
    for i, token in enumerate(vocab.tokens):
        if token in found and token != PAD:
            out[i] = found[token]
    missing = [i for i in words if vocab.tokens[i] not in found]
    # seeded random rows in vocab order: <UNK> / <EOS> where the source lacks them, then words
    fill = [i for i, token in enumerate(vocab.tokens) if token not in found and token != PAD]
    if fill:
        scale = float(out[present].std()) if present else 0.1
        rng = np.random.default_rng(seed)
        out[fill] = rng.normal(0.0, scale, size=(len(fill), dim)).astype(np.float32)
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


def object_word_source(folder: Path) -> Path:
    """The word vectors that name objects and rooms in the view features: a GloVe text file
    if the folder has one (its words come from no R2R split), else the `train_glove.npy` +
    `train_vocab.txt` pair. Never a pair built over other splits (R2R's `trainval_*` counts
    val instructions, so a name word would get a vector only because val text contains it)."""
    folder = Path(folder)
    sources = find_word_vector_sources(folder)
    texts = [s for s in sources if s.suffix == ".txt"]
    if texts:
        return texts[0]
    train = folder / "train_glove.npy"
    if train in sources:
        return train
    found = ", ".join(s.name for s in sources) or "nothing"
    raise FileNotFoundError(f"{folder}: the view features name objects with the training vocabulary's vectors "
                            f"(glove*.txt, or train_glove.npy + train_vocab.txt); found {found}")


def vocab_coverage(source: Path, vocab: Vocab) -> int:
    """How many tokens of `vocab` a `.npy` source holds (used to pick the best-matching pair)."""
    tokens = set(_npy_vocab_path(Path(source)).read_text(encoding="utf-8").splitlines())
    return sum(1 for t in vocab.tokens if t in tokens)
