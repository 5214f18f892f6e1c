"""Putting a generated world together: houses, splits, paths, instructions, augmented set,
and every file of the data directory.

Randomness: one `random.Random` stream per (seed, purpose, item), derived by hashing, so a
house, its paths and its instructions do not depend on how many other houses there are or on
the order of work, and nothing touches the global RNG.
"""

from __future__ import annotations

import hashlib
import math
import os
import random
import shutil
from dataclasses import dataclass
from pathlib import Path

import altr_core
from altr.data.generate import writer
from altr.data.generate.augment import corrupted_instruction
from altr.data.generate.grammar import instructions
from altr.data.generate.house import House, build_house, new_scan_id
from altr.data.generate.paths import path_length, sample_paths
from altr.data.generate.route import describe
from altr.data.generate.sizes import WorldSize, get_size
from altr.data.vocab import Vocab

SPLITS = ("train", "val_seen", "val_unseen", "test")
INSTRUCTIONS_PER_PATH = 3
AUG_PATH_ID_OFFSET = 100_000


def stream(seed: int, *tags: object) -> random.Random:
    """An independent, reproducible random stream for (seed, tags...)."""
    digest = hashlib.sha256(repr((seed, *tags)).encode()).digest()
    return random.Random(int.from_bytes(digest[:8], "little"))


@dataclass
class HouseSet:
    houses: list[House]
    train: list[str]
    val_unseen: list[str]
    test: list[str]


def build_houses(size: WorldSize, seed: int) -> HouseSet:
    """Every house of a world, in memory (the files are written from this)."""
    naming = stream(seed, "scan-ids")
    total = size.train_houses + size.val_unseen_houses + size.test_houses
    scans: list[str] = []
    while len(scans) < total:
        scan = new_scan_id(naming)
        if scan not in scans:
            scans.append(scan)
    houses = [build_house(stream(seed, "house", k), size.layout, scan) for k, scan in enumerate(scans)]
    a, b = size.train_houses, size.train_houses + size.val_unseen_houses
    return HouseSet(houses, scans[:a], scans[a:b], scans[b:])


def _shares(total: int, parts: int) -> list[int]:
    return [total // parts + (1 if k < total % parts else 0) for k in range(parts)]


def _record(world, house: House, path: list[str], heading: float, texts: list[str], index) -> dict:
    return {
        "distance": round(path_length(world, house.scan, path, index), 2),
        "scan": house.scan,
        "path_id": -1,
        "path": path,
        "heading": heading,
        "instructions": texts,
    }


def _paths_and_instructions(size: WorldSize, seed: int, houses: HouseSet, world) -> dict[str, list[dict]]:
    by_scan = {h.scan: h for h in houses.houses}
    plan: dict[str, list[tuple[str, int]]] = {name: [] for name in (*SPLITS, "aug")}
    for name, scans, total in (
        ("train", houses.train, size.train_paths),
        ("val_seen", houses.train, size.val_seen_paths),
        ("aug", houses.train, size.aug_paths),
        ("val_unseen", houses.val_unseen, size.val_unseen_paths),
        ("test", houses.test, size.test_paths),
    ):
        plan[name] = list(zip(scans, _shares(total, len(scans)), strict=True))
    out: dict[str, list[dict]] = {name: [] for name in plan}
    for house in houses.houses:
        rng = stream(seed, "paths", house.scan)
        taken: set[tuple[str, str]] = set()
        index = {vp: i for i, vp in enumerate(world.viewpoints(house.scan))}
        own = house.index()
        routes_of_house = []
        for name in ("train", "val_seen", "val_unseen", "test", "aug"):
            count = dict(plan[name]).get(house.scan, 0)
            for path in sample_paths(rng, world, house.scan, count, taken):
                heading = round(rng.uniform(0, 2 * math.pi), 3)
                route = describe(house, [own[v] for v in path], heading)
                if name != "aug":
                    routes_of_house.append(route)
                out[name].append({"record": _record(world, house, path, heading, [], index), "route": route})
        for name in ("train", "val_seen", "val_unseen", "test"):
            for item in out[name]:
                if item["record"]["scan"] == house.scan:
                    item["record"]["instructions"] = instructions(rng, house, item["route"], INSTRUCTIONS_PER_PATH)
        for item in out["aug"]:
            if item["record"]["scan"] != house.scan:
                continue
            donors = [r for r in routes_of_house if r is not item["route"]]
            text, quality, corruption = corrupted_instruction(rng, by_scan[house.scan], item["route"], donors)
            item["record"]["instructions"] = [text]
            item["record"]["quality"] = round(quality, 4)
            item["record"]["corruption"] = corruption
    return {name: [item["record"] for item in items] for name, items in out.items()}


def _finish_records(seed: int, splits: dict[str, list[dict]]) -> dict[str, list[dict]]:
    """Shuffle record order, number the paths (R2R numbers them across splits) and give the
    test split only its start viewpoint and no distance, like the real test file."""
    rng = stream(seed, "records")
    main = [r for name in SPLITS for r in splits[name]]
    ids = list(range(len(main)))
    rng.shuffle(ids)
    for record, path_id in zip(main, ids, strict=True):
        record["path_id"] = path_id
    for k, record in enumerate(splits["aug"]):
        record["path_id"] = AUG_PATH_ID_OFFSET + k
    finished = {}
    for name, records in splits.items():
        records = records[:]
        rng.shuffle(records)
        if name == "test":
            records = [{"scan": r["scan"], "path_id": r["path_id"], "path": r["path"][:1],
                        "heading": r["heading"], "instructions": r["instructions"]} for r in records]
        finished[name] = records
    return finished


def _readme(size: WorldSize, seed: int, houses: HouseSet, splits: dict[str, list[dict]]) -> str:
    counts = ", ".join(f"{name} {len(splits[name])}" for name in (*SPLITS, "aug"))
    return (
        "# Embedded world generated by altr.data.generate\n\n"
        f"size={size.name} seed={seed}. Synthetic houses in the layout of the real R2R data\n"
        "directory (connectivity/, R2R/, regions/, REVERIE/BBox/, glove/). No Matterport3D data.\n"
        f"Houses: train {len(houses.train)}, val_unseen {len(houses.val_unseen)}, test {len(houses.test)}.\n"
        f"Paths: {counts}. glove/ holds random vectors (no meaning).\n"
        "R2R/R2R_aug.json: one instruction per path plus `quality` (fraction of faithful\n"
        "segments) and `corruption` (what was done to it).\n"
    )


def generate_world(out_dir: str | os.PathLike[str], size: str = "smoke", seed: int = 0,
                   overwrite: bool = False) -> Path:
    """Write a complete embedded data directory (R2R layout) to `out_dir` and return it.

    Same (size, seed), same bytes. The directory is built beside `out_dir` and renamed into
    place, so a crash never leaves a half-written world. An existing non-empty `out_dir` is
    an error unless `overwrite`.
    """
    spec = get_size(size)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise TypeError(f"seed must be an int, got {seed!r}")
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"{out} exists and is not empty (pass overwrite=True to replace it)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    try:
        houses = build_houses(spec, seed)
        writer.write_connectivity(tmp, houses.houses)
        world = altr_core.load_world(tmp / "connectivity")
        splits = _finish_records(seed, _paths_and_instructions(spec, seed, houses, world))
        for name in SPLITS:
            writer.write_split(tmp, name, splits[name])
        writer.write_split(tmp, "aug", splits["aug"])
        train_vocab = Vocab.build(t for r in splits["train"] for t in r["instructions"]).tokens
        trainval_vocab = Vocab.build(
            t for name in ("train", "val_seen", "val_unseen") for r in splits[name] for t in r["instructions"]
        ).tokens
        writer.write_vocab(tmp / "R2R" / "train_vocab.txt", train_vocab)
        writer.write_vocab(tmp / "R2R" / "trainval_vocab.txt", trainval_vocab)
        writer.write_glove(tmp, "train", train_vocab, stream(seed, "glove", "train"))
        writer.write_glove(tmp, "trainval", trainval_vocab, stream(seed, "glove", "trainval"))
        writer.write_regions(tmp, houses.houses)
        writer.write_bboxes(tmp, houses.houses)
        (tmp / "README.md").write_text(_readme(spec, seed, houses, splits), encoding="utf-8")
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return out
