"""Object-semantic panorama features built from REVERIE-style per-view object annotations
and per-viewpoint room labels: the image-free visual input of this package (the real data
has no images and no CNN features; EnvDrop reaches 48.9 SR val-unseen with 42-d ground-truth
segmentation features, see REFERENCE.md).

Inputs (R2R layout):
- `REVERIE/BBox/<scan>_<viewpoint>.json`: {viewpoint: {objId: {name, visible_pos: [view],
  bbox2d: [[x, y, w, h], ...] in a 640x480 view, one per visible_pos]}}} (objects within 3 m);
- `regions/house_panos_gt.json` (scan -> viewpoint -> room index) and
  `regions/region_label.txt` (line i = `<code>,<label>` of room index i; 31 labels).

Per view v, the row is [objects (K + 1) | room (R)]:
- objects: for each category c, compress(sum of w*h / (640*480) over the boxes of objects of
  category c visible in view v); compress = sqrt by default, which keeps one full-frame object
  at 1.0 while lifting small objects (a 1 % box gives 0.1) above the large, frequent ones
  (walls, floors) that would otherwise dominate; column K ("other") pools every category seen
  in fewer than `min_count` TRAINING viewpoints (scans of R2R_train.json), so unseen-house
  categories never get a column of their own and D is the same for all splits;
- room: one-hot of the viewpoint's room type, the same in all 36 views.
Category names are normalised: lower-case, '#' joins words ("bath#cabinet" -> "bath cabinet"),
whitespace collapsed.

Fallbacks, counted in the cache's index.json `meta.fallbacks` and reported by the CLI: an
included viewpoint with no BBox file gets an all-zero object part (plus its room one-hot); one
with no room label gets an all-zero room part. Anything malformed is an error naming the file.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from altr.data.features.store import (
    CacheWriter,
    MemmapFeatureStore,
    features_cache_root,
    file_fingerprint,
)
from altr.data.orientation import N_VIEWS

if TYPE_CHECKING:
    from altr.data.features.source import DataSource

VIEW_AREA = 640.0 * 480.0
OTHER = "other"
VERSION = 1  # bump when the construction changes, so old caches are not reused

COMPRESSIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sqrt": np.sqrt,
    "log1p": np.log1p,
    "none": lambda x: x,
}


@dataclass(frozen=True)
class ObjectFeatureConfig:
    min_count: int = 20  # training viewpoints a category must appear in to get its own column
    compress: str = "sqrt"  # a key of COMPRESSIONS

    def __post_init__(self) -> None:
        if self.compress not in COMPRESSIONS:
            raise ValueError(
                f"compress must be one of {sorted(COMPRESSIONS)}, got {self.compress!r}"
            )
        if self.min_count < 1:
            raise ValueError(f"min_count must be >= 1, got {self.min_count}")


def normalise_name(raw: str) -> str:
    return " ".join(raw.lower().replace("#", " ").split())


# (category, view, area fraction) for every visible box of one viewpoint; None = no file.
Boxes = list[tuple[str, int, float]]


def parse_bbox_file(path: Path, viewpoint: str) -> Boxes:
    """The boxes of one annotation file, validated (errors name the file and object)."""
    try:
        with path.open("rb") as handle:
            data = json.load(handle)
    except json.JSONDecodeError as err:
        raise ValueError(
            f"{path}: malformed JSON at line {err.lineno} column {err.colno}: {err.msg}"
        ) from None
    except UnicodeDecodeError as err:
        raise ValueError(f"{path}: not UTF-8 text ({err.reason})") from None
    if not isinstance(data, dict) or list(data) != [viewpoint]:
        found = list(data)[:3] if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{path}: expected one top-level key {viewpoint!r}, got {found}")
    objects = data[viewpoint]
    if not isinstance(objects, dict):
        raise ValueError(f"{path}: objects of {viewpoint!r} must be a JSON object")
    boxes: Boxes = []
    for obj_id, obj in objects.items():
        where = f"{path}: object {obj_id}"
        try:
            name, views, bboxes = obj["name"], obj["visible_pos"], obj["bbox2d"]
        except (KeyError, TypeError):
            raise ValueError(f"{where}: needs 'name', 'visible_pos' and 'bbox2d'") from None
        if not isinstance(name, str) or not isinstance(views, list) or not isinstance(bboxes, list):
            raise ValueError(f"{where}: 'name' must be a string, 'visible_pos' and 'bbox2d' lists")
        if len(views) != len(bboxes):
            raise ValueError(f"{where}: {len(views)} visible_pos but {len(bboxes)} bbox2d")
        category = normalise_name(name) or OTHER
        for view, box in zip(views, bboxes, strict=True):
            if isinstance(view, bool) or not isinstance(view, int) or not 0 <= view < N_VIEWS:
                raise ValueError(
                    f"{where}: visible_pos {view!r} is not a view index 0..{N_VIEWS - 1}"
                )
            if not isinstance(box, list) or len(box) != 4:
                raise ValueError(f"{where}: bbox2d {box!r} is not [x, y, w, h]")
            w, h = box[2], box[3]
            if (
                not all(isinstance(v, int | float) and np.isfinite(v) for v in box)
                or w < 0
                or h < 0
            ):
                raise ValueError(f"{where}: bbox2d {box!r} needs finite numbers and w, h >= 0")
            boxes.append((category, view, w * h / VIEW_AREA))
    return boxes


def _parse_scan(bbox_dir: str, scan: str, viewpoints: list[str]) -> list[Boxes | None]:
    out: list[Boxes | None] = []
    for viewpoint in viewpoints:
        path = Path(bbox_dir) / f"{scan}_{viewpoint}.json"
        out.append(parse_bbox_file(path, viewpoint) if path.is_file() else None)
    return out


def read_room_labels(regions_dir: Path) -> list[str]:
    path = regions_dir / "region_label.txt"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: room label list not found")
    labels = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        code, sep, label = line.partition(",")
        if not sep or not code or not label:
            raise ValueError(f"{path}: line {lineno} is not '<code>,<label>': {line!r}")
        labels.append(label)
    return labels


def read_room_index(regions_dir: Path, n_labels: int) -> dict[str, dict[str, int]]:
    from altr.data.records import read_json

    path = regions_dir / "house_panos_gt.json"
    data = read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected scan -> viewpoint -> room index")
    for scan, rooms in data.items():
        if not isinstance(rooms, dict):
            raise ValueError(f"{path}: scan {scan!r}: expected viewpoint -> room index")
        for viewpoint, room in rooms.items():
            if isinstance(room, bool) or not isinstance(room, int) or not 0 <= room < n_labels:
                raise ValueError(
                    f"{path}: scan {scan!r} viewpoint {viewpoint!r}: room {room!r} is not in 0..{n_labels - 1}"
                )
    return data


def _inputs_fingerprint(dd: DataSource, config: ObjectFeatureConfig) -> str:
    bbox_dir = dd.root / "REVERIE" / "BBox"
    listing = sorted((e.name, e.stat().st_size, e.stat().st_mtime_ns) for e in os.scandir(bbox_dir))
    connectivity = sorted((dd.root / "connectivity").glob("*_connectivity.json"))
    extra = json.dumps([VERSION, asdict(config), listing])
    return file_fingerprint(
        dd.root / "regions" / "house_panos_gt.json",
        dd.root / "regions" / "region_label.txt",
        dd.split_path("train"),
        *connectivity,
        extra=extra,
    )


def object_cache_folder(dd: DataSource, config: ObjectFeatureConfig) -> Path:
    bbox_dir = dd.root / "REVERIE" / "BBox"
    if not bbox_dir.is_dir():
        raise FileNotFoundError(
            f"{bbox_dir}: REVERIE object annotations not found (needed by the 'objects' feature source)"
        )
    return features_cache_root() / f"objects-{_inputs_fingerprint(dd, config)}"


def build_object_features(
    dd: DataSource,
    config: ObjectFeatureConfig,
    final: Path,
    progress: bool = False,
    workers: int | None = None,
) -> MemmapFeatureStore:
    """Build the cache for every viewpoint of dd.world. `workers` processes parse the
    annotation files (None: half the cores, at most 4); the output does not depend on it."""
    from tqdm import tqdm

    started = time.perf_counter()
    bbox_dir = dd.root / "REVERIE" / "BBox"
    regions_dir = dd.root / "regions"
    labels = read_room_labels(regions_dir)
    rooms = read_room_index(regions_dir, len(labels))
    world = dd.world
    scans = sorted(world.scans)
    per_scan = {scan: list(world.viewpoints(scan)) for scan in scans}
    train_scans = sorted({record.scan for record in dd.split("train")})
    # parsing is ~1 s of json per core; processes only pay off with cores to spare
    workers = max(1, min(4, (os.cpu_count() or 1) // 2)) if workers is None else workers

    parsed: dict[str, list[Boxes | None]] = {}
    bar = tqdm(
        total=len(scans), unit="scan", desc="reading object annotations", disable=not progress
    )
    if workers > 1:
        # spawn, not fork: the caller may hold threads (torch, tqdm) that a fork would copy mid-lock
        with ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn")
        ) as pool:
            futures = {
                scan: pool.submit(_parse_scan, str(bbox_dir), scan, per_scan[scan])
                for scan in scans
            }
            for scan in scans:
                parsed[scan] = futures[scan].result()
                bar.update(1)
    else:
        for scan in scans:
            parsed[scan] = _parse_scan(str(bbox_dir), scan, per_scan[scan])
            bar.update(1)
    bar.close()

    # Category vocabulary: document frequency over training viewpoints only.
    frequency: Counter[str] = Counter()
    for scan in train_scans:
        for boxes in parsed.get(scan, []):
            if boxes:
                frequency.update({category for category, _, _ in boxes})
    categories = sorted(
        (c for c, n in frequency.items() if n >= config.min_count and c != OTHER),
        key=lambda c: (-frequency[c], c),
    )
    column = {c: i for i, c in enumerate(categories)}
    n_objects = len(categories) + 1  # + OTHER
    dim = n_objects + len(labels)
    compress = COMPRESSIONS[config.compress]

    keys: list[tuple[str, str]] = []
    fallbacks = Counter[str]()
    boxes_other = 0
    no_objects = 0
    with CacheWriter(final, source="objects") as writer:
        array = writer.allocate(sum(len(v) for v in per_scan.values()), dim)
        row = 0
        for scan in scans:
            scan_rooms = rooms.get(scan, {})
            for viewpoint, boxes in zip(per_scan[scan], parsed[scan], strict=True):
                block = np.zeros((N_VIEWS, dim), dtype=np.float64)
                if boxes is None:
                    fallbacks["no_bbox_file"] += 1
                elif boxes:
                    cols = np.array(
                        [column.get(c, n_objects - 1) for c, _, _ in boxes], dtype=np.int64
                    )
                    views = np.array([v for _, v, _ in boxes], dtype=np.int64)
                    areas = np.array([a for _, _, a in boxes], dtype=np.float64)
                    boxes_other += int((cols == n_objects - 1).sum())
                    np.add.at(block, (views, cols), areas)
                    block[:, :n_objects] = compress(block[:, :n_objects])
                else:
                    no_objects += 1  # an annotated viewpoint with nothing within 3 m: real zeros
                room = scan_rooms.get(viewpoint)
                if room is None:
                    fallbacks["no_room_label"] += 1
                else:
                    block[:, n_objects + room] = 1.0
                array[row] = block
                keys.append((scan, viewpoint))
                row += 1
        category_file = {
            "categories": [*categories, OTHER],
            "train_frequency": {c: frequency[c] for c in categories},
            "rooms": labels,
            "layout": {"objects": [0, n_objects], "room": [n_objects, dim]},
            "train_scans": train_scans,
            "config": asdict(config),
        }
        meta = {
            "dim": dim,
            "config": asdict(config),
            "n_categories": n_objects,
            "n_rooms": len(labels),
            "fallbacks": {k: v for k, v in fallbacks.items() if v},
            "boxes_pooled_as_other": boxes_other,
            "viewpoints_without_objects": no_objects,
            "build_seconds": round(time.perf_counter() - started, 3),
            "workers": workers,
        }
        return writer.commit(keys, meta, extra_files={"categories.json": category_file})


def open_object_features(
    dd: DataSource, progress: bool = False, workers: int | None = None, **options: Any
) -> MemmapFeatureStore:
    config = ObjectFeatureConfig(**options)
    final = object_cache_folder(dd, config)
    if (final / "index.json").is_file():
        return MemmapFeatureStore(final)
    return build_object_features(dd, config, final, progress=progress, workers=workers)
