"""Word-grounded object semantics: panorama features that live in the word space the
language encoder reads (the GloVe vectors of the R2R vocabulary), built from the same
REVERIE per-view object annotations and room labels as the "objects" bag.

Per view v the row is [objects (E) | room (E) | statistics (2)], E the size of the word space:
- objects: sum over the categories c visible in v of w_c * g(c), where w_c = compress(sum of
  the box area fractions of c's objects in v) (sqrt by default, as in the bag: one full-frame
  object weighs 1, a 1 % box 0.1) and g(c) the mean word vector of the words of c's name
  ("bath#cabinet" -> mean of g(bath), g(cabinet));
- room: g(room label) of the viewpoint (alternatives such as "familyroom/family room" are
  pooled into one mean over their words), the same in all 36 views;
- statistics: log1p(number of boxes in v) and sqrt(total box area fraction of v).

Words are looked up in the training vocabulary's vectors (DataSource.word_vectors of
DataSource.vocab(), exactly the rows the language encoder is initialised with), so "sofa" in a
view and "sofa" in an instruction start as the same vector: grounding, not leakage, since a
category name belongs to no particular instruction. A name none of whose words is in the
vocabulary contributes only to the statistics (counted in meta.unnamed_categories). The
features are not standardised per dimension here; the trainer applies one global scale
(PretrainConfig.feature_norm = "global").

The word space is the GloVe space itself (`components` = 0, E = 300) or its projection on the
top `components` principal axes of the vocabulary's vectors (default 100, E = 100): a linear
map of the same space, so words and views still meet in one geometry, at a third of the
width. Measured on the real data (default towers, one core): 602-d rows train at 228 pairs/s
against 549 for the 142-d bag, since every view of every step goes through the attention key
and the NVS scorer; 202-d rows keep a 5-epoch run within the real-data scale's budget.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from altr.data.features.objects import (
    COMPRESSIONS,
    Boxes,
    _inputs_fingerprint,
    _parse_scan,
    read_room_index,
    read_room_labels,
)
from altr.data.features.store import (
    CacheWriter,
    MemmapFeatureStore,
    features_cache_root,
    file_fingerprint,
)
from altr.data.orientation import N_VIEWS
from altr.data.vocab import SPECIALS, Vocab, tokenize

if TYPE_CHECKING:
    from altr.data.features.source import DataSource

VERSION = 2  # bump when the construction changes, so old caches are not reused
N_STATS = 2
# The projected word space is rounded to this grid (1.5e-8, about a float32 ulp of a word
# vector's entries): LAPACK's SVD and BLAS's product differ in their last bits between thread
# counts and CPU kernels, and without the rounding those bits reached the cache, so one
# machine's build was not another's (real 'sight' build: 5 digests from 4 OpenBLAS kernels x
# 1-2 threads before, one after). What follows is elementwise arithmetic, the same on every
# CPU, so equal word tables give equal caches.
WORD_GRID = 2.0**-26


@dataclass(frozen=True)
class GroundedFeatureConfig:
    compress: str = "sqrt"  # a key of altr.data.features.objects.COMPRESSIONS
    dim: int = 300  # word-vector size of the source
    components: int = 100  # principal axes of the word space kept (0 = all `dim`)

    def __post_init__(self) -> None:
        if self.compress not in COMPRESSIONS:
            raise ValueError(f"compress must be one of {sorted(COMPRESSIONS)}, got {self.compress!r}")
        if self.dim < 1:
            raise ValueError(f"dim must be >= 1, got {self.dim}")
        if not 0 <= self.components <= self.dim:
            raise ValueError(f"components must be in 0..{self.dim}, got {self.components}")


def principal_projection(vectors: np.ndarray, components: int) -> np.ndarray:
    """(E_in, components) orthonormal axes of largest variance of `vectors` (rows), with a
    deterministic sign (largest-magnitude entry of each axis positive)."""
    centred = vectors - vectors.mean(0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axes = vt[:components].T
    signs = np.sign(axes[np.abs(axes).argmax(0), np.arange(axes.shape[1])])
    return axes * np.where(signs == 0, 1.0, signs)


def name_words(name: str) -> list[str]:
    """The vocabulary words of a category or room name: '#', '/' and '-' separate words."""
    return tokenize(name.replace("#", " ").replace("/", " ").replace("-", " "))


class WordSpace:
    """Mean word vector of a name, from a vocabulary and its (V, E) vectors."""

    def __init__(self, vocab: Vocab, vectors: np.ndarray, components: int = 0):
        if vectors.shape[0] != len(vocab):
            raise ValueError(f"{vectors.shape[0]} word vectors for {len(vocab)} vocabulary tokens")
        self.index = {t: i for i, t in enumerate(vocab.tokens) if t not in SPECIALS}
        self.vectors = np.asarray(vectors, dtype=np.float64)
        if components:
            words = self.vectors[sorted(self.index.values())]
            projected = self.vectors @ principal_projection(words, components)
            self.vectors = np.round(projected / WORD_GRID) * WORD_GRID  # exact: a power of two
        self.dim = int(self.vectors.shape[1])

    def embed(self, name: str) -> np.ndarray | None:
        rows = [self.index[w] for w in name_words(name) if w in self.index]
        return self.vectors[rows].mean(0) if rows else None


def grounded_view_block(boxes: Boxes | None, room_vector: np.ndarray | None, words: WordSpace,
                        compress, embedded: dict[str, np.ndarray | None]) -> np.ndarray:
    """(36, 2E + 2) rows of one viewpoint (see the module docstring). `embedded` caches
    name -> vector (None: no known word)."""
    dim = words.dim
    block = np.zeros((N_VIEWS, 2 * dim + N_STATS), dtype=np.float64)
    if boxes:
        area = np.zeros(N_VIEWS)
        count = np.zeros(N_VIEWS)
        per_category: dict[tuple[int, str], float] = {}
        for category, view, fraction in boxes:
            per_category[(view, category)] = per_category.get((view, category), 0.0) + fraction
            area[view] += fraction
            count[view] += 1
        for (view, category), fraction in per_category.items():
            if category not in embedded:
                embedded[category] = words.embed(category)
            vector = embedded[category]
            if vector is not None:
                block[view, :dim] += float(compress(np.array(fraction))) * vector
        block[:, 2 * dim] = np.log1p(count)
        block[:, 2 * dim + 1] = np.sqrt(area)
    if room_vector is not None:
        block[:, dim : 2 * dim] = room_vector
    return block


def grounded_cache_folder(dd: DataSource, config: GroundedFeatureConfig, vector_source: Path) -> Path:
    bbox_dir = dd.root / "REVERIE" / "BBox"
    if not bbox_dir.is_dir():
        raise FileNotFoundError(f"{bbox_dir}: REVERIE object annotations not found (needed by the 'grounded' source)")
    from altr.data.features.objects import ObjectFeatureConfig

    inputs = _inputs_fingerprint(dd, ObjectFeatureConfig(compress=config.compress))
    key = file_fingerprint(vector_source, extra=json.dumps([VERSION, asdict(config), inputs]))
    return features_cache_root() / f"grounded-{key}"


def _vector_source(dd: DataSource) -> Path:
    from altr.data.glove import object_word_source

    return object_word_source(dd.root / "glove")


def build_grounded_features(dd: DataSource, config: GroundedFeatureConfig, final: Path, vocab: Vocab,
                            vectors: np.ndarray, progress: bool = False) -> MemmapFeatureStore:
    from tqdm import tqdm

    started = time.perf_counter()
    bbox_dir = dd.root / "REVERIE" / "BBox"
    labels = read_room_labels(dd.root / "regions")
    rooms = read_room_index(dd.root / "regions", len(labels))
    words = WordSpace(vocab, vectors, config.components)
    room_vectors = [words.embed(label) for label in labels]
    compress = COMPRESSIONS[config.compress]
    world = dd.world
    scans = sorted(world.scans)
    embedded: dict[str, np.ndarray | None] = {}
    fallbacks: Counter[str] = Counter()
    box_categories: Counter[str] = Counter()
    keys: list[tuple[str, str]] = []
    dim = 2 * words.dim + N_STATS
    with CacheWriter(final, source="grounded") as writer:
        array = writer.allocate(sum(len(world.viewpoints(s)) for s in scans), dim)
        row = 0
        for scan in tqdm(scans, unit="scan", desc="grounded object features", disable=not progress):
            viewpoints = list(world.viewpoints(scan))
            scan_rooms = rooms.get(scan, {})
            for viewpoint, boxes in zip(viewpoints, _parse_scan(str(bbox_dir), scan, viewpoints), strict=True):
                if boxes is None:
                    fallbacks["no_bbox_file"] += 1
                else:
                    box_categories.update(c for c, _, _ in boxes)
                room = scan_rooms.get(viewpoint)
                if room is None:
                    fallbacks["no_room_label"] += 1
                array[row] = grounded_view_block(boxes, None if room is None else room_vectors[room], words,
                                                 compress, embedded)
                keys.append((scan, viewpoint))
                row += 1
        unnamed = sorted(c for c, v in embedded.items() if v is None)
        meta: dict[str, Any] = {
            "dim": dim,
            "config": asdict(config),
            "layout": {"objects": [0, words.dim], "room": [words.dim, 2 * words.dim],
                       "statistics": [2 * words.dim, dim]},
            "categories": len(embedded),
            "unnamed_categories": len(unnamed),
            "boxes_of_unnamed_categories": int(sum(box_categories[c] for c in unnamed)),
            "boxes": int(sum(box_categories.values())),
            "rooms_without_vector": [labels[i] for i, v in enumerate(room_vectors) if v is None],
            "fallbacks": {k: v for k, v in fallbacks.items() if v},
            "build_seconds": round(time.perf_counter() - started, 3),
        }
        return writer.commit(keys, meta, extra_files={"unnamed_categories.json": unnamed})


def open_grounded_features(dd: DataSource, progress: bool = False, **options: Any) -> MemmapFeatureStore:
    config = GroundedFeatureConfig(**options)
    vocab = dd.vocab()
    source = _vector_source(dd)
    final = grounded_cache_folder(dd, config, source)
    if (final / "index.json").is_file():
        return MemmapFeatureStore(final)
    vectors, _ = dd.word_vectors(vocab, dim=config.dim, path=source)
    return build_grounded_features(dd, config, final, vocab, vectors, progress=progress)
