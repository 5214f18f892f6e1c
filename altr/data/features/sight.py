"""Line-of-sight semantics: each of the 36 views of a viewpoint describes what a camera
pointed that way would see, so a direction says where it leads ("the view towards the
kitchen door says kitchen"), which the `grounded` source cannot: there every view carries
the current viewpoint's room.

Per view v of viewpoint i the row is [objects (E) | room ahead (E) | objects ahead (E) |
room here (E) | statistics (4)], E the size of the word space:
- objects: the REVERIE objects annotated at i in view v, as in `grounded` (sum over the
  categories c in v of compress(area fraction of c) * g(c));
- room ahead: the distance-weighted mean g(room) of the viewpoints j that i sees (the
  connectivity file's `visible` list) whose direction from i falls in view v, with weights
  exp(-d_ij / DECAY_M): the nearest ones dominate, so a doorway's view is mostly the room
  behind it once its first viewpoint lies past the door;
- objects ahead: the same weighted mean of each such j's surroundings (the sum of j's
  per-view object rows over its 36 views, divided by 12, about one sweep of the horizon);
- room here: g(room label of i), the same in all 36 views (where the agent stands);
- statistics: log1p(number of boxes in v), sqrt(total box area of v), log1p(distance to the
  nearest viewpoint seen in v) and the total split weight of the viewpoints seen in v
  (0 where v sees none: a wall or a window).

A seen viewpoint's direction (heading from +y clockwise, elevation, from the two poses)
falls in the view row of its elevation (the nearest of -30, 0, +30 degrees) and is split
linearly between the two view columns whose headings bracket it, so features change
smoothly with the direction rather than jumping at a column's edge.

Only the connectivity graphs (poses, `visible`, `included`), the REVERIE annotations, the
room labels and the word vectors go in: never an R2R path, instruction or split, so a view's
feature is the same whatever task reads it. The word space is that of the names themselves
(the words of every category and room name found in the vector source), projected on its
top `components` principal axes. The vector source is a GloVe text file or the R2R *train*
vocabulary's pair (`altr.data.glove.object_word_source`), never `trainval_*`, whose words
include those of val instructions: a val-only word must not give a view its vector.

These are ground-truth semantics (annotated objects and room types), comparable to the
ground-truth-segmentation agents of the "environment bias" study, not to ResNet features.
"""

from __future__ import annotations

import json
import math
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from altr.data.features.grounded import (
    GroundedFeatureConfig,
    WordSpace,
    grounded_view_block,
    name_words,
)
from altr.data.features.objects import COMPRESSIONS, _parse_scan, read_room_index, read_room_labels
from altr.data.features.store import (
    CacheWriter,
    MemmapFeatureStore,
    features_cache_root,
    file_fingerprint,
)
from altr.data.orientation import ELEVATION_STEP, HEADING_STEP, N_HEADINGS, N_VIEWS
from altr.data.vocab import SPECIALS, Vocab

if TYPE_CHECKING:
    from altr.data.features.source import DataSource

VERSION = 2  # bump when the construction changes, so old caches are not reused
N_STATS = 4
DECAY_M = 3.0  # metres: a viewpoint 3 m further away weighs e times less
SURROUNDINGS_SCALE = 1.0 / N_HEADINGS  # a viewpoint's 36 object rows summed ~ three sweeps


@dataclass(frozen=True)
class SightFeatureConfig(GroundedFeatureConfig):
    """The options of `grounded` (compression, word-vector size, principal axes kept), with a
    smaller word space: four blocks per view instead of two."""

    components: int = 64


@dataclass(frozen=True)
class ScanGeometry:
    """A connectivity file's poses and visibility, in its own record order."""

    ids: list[str]
    positions: np.ndarray  # (n, 3) metres
    included: np.ndarray  # (n,) bool
    visible: np.ndarray  # (n, n) bool


def read_scan_geometry(path: Path) -> ScanGeometry:
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: not a readable connectivity JSON ({err})") from None
    n = len(records)
    try:
        ids = [str(r["image_id"]) for r in records]
        positions = np.array([[r["pose"][3], r["pose"][7], r["pose"][11]] for r in records], dtype=np.float64)
        included = np.array([bool(r["included"]) for r in records], dtype=bool)
        visible = np.array([r["visible"] for r in records], dtype=bool).reshape(n, -1)
    except (KeyError, IndexError, TypeError) as err:
        raise ValueError(f"{path}: a record lacks image_id, pose[16], included or visible ({err})") from None
    if visible.shape != (n, n):
        raise ValueError(f"{path}: `visible` lists must have {n} entries each, got {visible.shape[1]}")
    return ScanGeometry(ids, positions.reshape(n, 3), included, visible)


def direction_weights(source: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each target position (m, 3) seen from `source` (3,): the two views it falls in
    (m, 2) and their split weights (m, 2), summing to 1 (see the module docstring)."""
    delta = targets - source[None, :]
    heading = np.arctan2(delta[:, 0], delta[:, 1]) % (2 * math.pi)
    elevation = np.arctan2(delta[:, 2], np.hypot(delta[:, 0], delta[:, 1]))
    row = np.clip(np.rint(elevation / ELEVATION_STEP).astype(np.int64) + 1, 0, 2)
    column = heading / HEADING_STEP
    left = np.floor(column).astype(np.int64) % N_HEADINGS
    frac = column - np.floor(column)
    views = np.stack([row * N_HEADINGS + left, row * N_HEADINGS + (left + 1) % N_HEADINGS], axis=1)
    return views, np.stack([1.0 - frac, frac], axis=1)


def sight_block(i: int, geometry: ScanGeometry, own: np.ndarray, rooms: list[np.ndarray | None],
                objects: list[np.ndarray | None], dim: int) -> np.ndarray:
    """(36, 4E + 4) rows of viewpoint i: `own` its (36, 2E + 2) grounded rows (objects, room
    here, box statistics); `rooms[j]` / `objects[j]` the room vector and surroundings of each
    record j of the scan (None: unknown or not included)."""
    block = np.zeros((N_VIEWS, 4 * dim + N_STATS), dtype=np.float64)
    block[:, :dim] = own[:, :dim]
    block[:, 3 * dim : 4 * dim] = own[:, dim : 2 * dim]
    block[:, 4 * dim : 4 * dim + 2] = own[:, 2 * dim :]
    seen = np.flatnonzero(geometry.visible[i] & geometry.included)
    seen = seen[seen != i]
    if not len(seen):
        return block
    distance = np.linalg.norm(geometry.positions[seen] - geometry.positions[i], axis=1)
    views, split = direction_weights(geometry.positions[i], geometry.positions[seen])
    near = np.exp(-distance / DECAY_M)
    room_sum = np.zeros((N_VIEWS, dim))
    room_weight = np.zeros(N_VIEWS)
    object_sum = np.zeros((N_VIEWS, dim))
    object_weight = np.zeros(N_VIEWS)
    nearest = np.full(N_VIEWS, np.inf)
    presence = np.zeros(N_VIEWS)
    for k, j in enumerate(seen):
        for view, share in zip(views[k], split[k], strict=True):
            if share <= 0.0:
                continue
            weight = share * near[k]
            presence[view] += share
            nearest[view] = min(nearest[view], distance[k])
            room, surroundings = rooms[j], objects[j]
            if room is not None:
                room_sum[view] += weight * room
                room_weight[view] += weight
            if surroundings is not None:
                object_sum[view] += weight * surroundings
                object_weight[view] += weight
    some_room, some_objects = room_weight > 0, object_weight > 0
    block[some_room, dim : 2 * dim] = room_sum[some_room] / room_weight[some_room, None]
    block[some_objects, 2 * dim : 3 * dim] = object_sum[some_objects] / object_weight[some_objects, None]
    finite = np.isfinite(nearest)
    block[finite, 4 * dim + 2] = np.log1p(nearest[finite])
    block[:, 4 * dim + 3] = presence
    return block


def names_word_space(source: Path, names: set[str], config: SightFeatureConfig) -> WordSpace:
    """The word space of the words of `names` that `source` holds (see the module docstring)."""
    from altr.data.glove import read_glove_text, read_npy_vectors

    wanted = {w for name in names for w in name_words(name)}
    found = read_npy_vectors(source) if source.suffix == ".npy" else read_glove_text(source, wanted, config.dim)
    words = sorted(w for w in wanted if w in found and w not in SPECIALS)
    if not words:
        raise ValueError(f"{source}: holds none of the words of the {len(names)} object and room names")
    vectors = np.zeros((len(SPECIALS) + len(words), config.dim), dtype=np.float64)
    for row, word in enumerate(words, start=len(SPECIALS)):
        if found[word].shape != (config.dim,):
            raise ValueError(f"{source}: vectors have dimension {found[word].shape[0]}, expected {config.dim}")
        vectors[row] = found[word]
    components = min(config.components, len(words))
    return WordSpace(Vocab([*SPECIALS, *words]), vectors, components)


def vector_source(dd: DataSource) -> Path:
    """The data dir's object-name vectors (altr.data.glove.object_word_source)."""
    from altr.data.glove import object_word_source

    return object_word_source(dd.root / "glove")


def _inputs(dd: DataSource) -> tuple[Path, list[Path]]:
    bbox_dir = dd.root / "REVERIE" / "BBox"
    if not bbox_dir.is_dir():
        raise FileNotFoundError(f"{bbox_dir}: REVERIE object annotations not found (needed by the 'sight' source)")
    connectivity = sorted((dd.root / "connectivity").glob("*_connectivity.json"))
    if not connectivity:
        raise FileNotFoundError(f"{dd.root / 'connectivity'}: no connectivity graphs (needed by the 'sight' source)")
    return bbox_dir, connectivity


def sight_cache_folder(dd: DataSource, config: SightFeatureConfig) -> Path:
    import os

    bbox_dir, connectivity = _inputs(dd)
    listing = sorted((e.name, e.stat().st_size, e.stat().st_mtime_ns) for e in os.scandir(bbox_dir))
    key = file_fingerprint(vector_source(dd), dd.root / "regions" / "house_panos_gt.json",
                           dd.root / "regions" / "region_label.txt", *connectivity,
                           extra=json.dumps([VERSION, DECAY_M, asdict(config), listing]))
    return features_cache_root() / f"sight-{key}"


def build_sight_features(dd: DataSource, config: SightFeatureConfig, final: Path,
                         progress: bool = False) -> MemmapFeatureStore:
    from tqdm import tqdm

    started = time.perf_counter()
    bbox_dir, _ = _inputs(dd)
    labels = read_room_labels(dd.root / "regions")
    rooms = read_room_index(dd.root / "regions", len(labels))
    world = dd.world
    scans = sorted(world.scans)
    per_scan = {}
    names: set[str] = set(labels)
    for scan in scans:
        path = dd.connectivity_dir / f"{scan}_connectivity.json"
        geometry = read_scan_geometry(path)
        boxes = _parse_scan(str(bbox_dir), scan, geometry.ids)
        names |= {c for b in boxes if b for c, _, _ in b}
        per_scan[scan] = (geometry, boxes)
    words = vector_source(dd)
    space = names_word_space(words, names, config)
    room_vectors = [space.embed(label) for label in labels]
    compress = COMPRESSIONS[config.compress]
    embedded: dict[str, np.ndarray | None] = {}
    fallbacks: Counter[str] = Counter()
    keys: list[tuple[str, str]] = []
    dim = 4 * space.dim + N_STATS
    with CacheWriter(final, source="sight") as writer:
        array = writer.allocate(sum(len(world.viewpoints(s)) for s in scans), dim)
        row = 0
        for scan in tqdm(scans, unit="scan", desc="line-of-sight features", disable=not progress):
            geometry, boxes = per_scan[scan]
            scan_rooms = rooms.get(scan, {})
            room_of = [None if scan_rooms.get(vp) is None else room_vectors[scan_rooms[vp]] for vp in geometry.ids]
            own = [grounded_view_block(b, r, space, compress, embedded) for b, r in zip(boxes, room_of, strict=True)]
            surroundings = [o[:, : space.dim].sum(0) * SURROUNDINGS_SCALE if b is not None else None
                            for o, b in zip(own, boxes, strict=True)]
            record = {vp: k for k, vp in enumerate(geometry.ids)}
            for viewpoint in world.viewpoints(scan):
                k = record.get(viewpoint)
                if k is None:
                    raise ValueError(f"{scan}: viewpoint {viewpoint!r} of the world is not in its connectivity file")
                if boxes[k] is None:
                    fallbacks["no_bbox_file"] += 1
                if room_of[k] is None:
                    fallbacks["no_room_label"] += 1
                array[row] = sight_block(k, geometry, own[k], room_of, surroundings, space.dim)
                keys.append((scan, viewpoint))
                row += 1
        e = space.dim
        meta: dict[str, Any] = {
            "dim": dim,
            "config": asdict(config),
            "decay_m": DECAY_M,
            "word_source": words.name,
            "layout": {"objects": [0, e], "room_ahead": [e, 2 * e], "objects_ahead": [2 * e, 3 * e],
                       "room_here": [3 * e, 4 * e], "statistics": [4 * e, dim]},
            "categories": len(embedded),
            "unnamed_categories": sorted(c for c, v in embedded.items() if v is None),
            "rooms_without_vector": [labels[i] for i, v in enumerate(room_vectors) if v is None],
            "fallbacks": {k: v for k, v in fallbacks.items() if v},
            "build_seconds": round(time.perf_counter() - started, 3),
        }
        return writer.commit(keys, meta)


def open_sight_features(dd: DataSource, progress: bool = False, **options: Any) -> MemmapFeatureStore:
    config = SightFeatureConfig(**options)
    final = sight_cache_folder(dd, config)
    if (final / "index.json").is_file():
        return MemmapFeatureStore(final)
    return build_sight_features(dd, config, final, progress=progress)
