"""Writing a generated world in exactly the byte format of the real data directory:
compact connectivity JSON, R2R JSON as Python 2's json.dump(indent=2) wrote it (", " before
each newline), indent-2 region and REVERIE files, no trailing newline after JSON, vocab files
one token a line."""

from __future__ import annotations

import json
import random
from pathlib import Path

import numpy as np

from altr.data.generate.catalogue import REGION_LABELS, ROOM_KINDS
from altr.data.generate.house import House, pose_matrix
from altr.data.vocab import SPECIALS

GLOVE_DIM = 300


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def _pose_number(value: float) -> float | int:
    # Matterport3D poses carry 6 significant digits; the homogeneous row is written as ints.
    rounded = float(f"{value:.6g}")
    return 0 if rounded == 0 else rounded


def connectivity_records(house: House) -> list[dict]:
    n = len(house.viewpoints)
    unobstructed = np.zeros((n, n), dtype=bool)
    for a, b in house.edges:
        unobstructed[a, b] = unobstructed[b, a] = True
    records = []
    for i, vp in enumerate(house.viewpoints):
        pose = pose_matrix(vp)
        records.append({
            "image_id": vp.image_id,
            "pose": [_pose_number(v) for v in pose[:12]] + [0, 0, 0, 1],
            "included": vp.included,
            "visible": house.visible[i].tolist(),
            "unobstructed": unobstructed[i].tolist(),
            "height": vp.height,
        })
    return records


def write_connectivity(root: Path, houses: list[House]) -> None:
    for house in houses:
        text = json.dumps(connectivity_records(house), separators=(",", ":"))
        _write(root / "connectivity" / f"{house.scan}_connectivity.json", text)
    _write(root / "connectivity" / "scans.txt", "".join(f"{s}\n" for s in sorted(h.scan for h in houses)))


def write_regions(root: Path, houses: list[House]) -> None:
    labels = {}
    for house in houses:
        per_vp = {vp.image_id: _region_index(house, vp.room) for vp in house.viewpoints}
        labels[house.scan] = dict(sorted(per_vp.items()))
    _write(root / "regions" / "house_panos_gt.json", json.dumps(labels, indent=2))
    _write(root / "regions" / "region_label.txt", "\n".join(REGION_LABELS))


def _region_index(house: House, room: int) -> int:
    return REGION_LABELS.index(ROOM_KINDS[house.layout.rooms[room].kind].label)


def bbox_record(house: House, vp_index: int) -> dict:
    vp = house.viewpoints[vp_index]
    seen = house.seen[vp_index]
    objects = {}
    for k in sorted(seen, key=lambda k: int(house.objects[k].object_id)):
        views = seen[k]
        objects[house.objects[k].object_id] = {
            "name": house.objects[k].name,
            "visible_pos": list(views),
            "bbox2d": [views[v] for v in views],
        }
    return {vp.image_id: objects}


def write_bboxes(root: Path, houses: list[House]) -> None:
    folder = root / "REVERIE" / "BBox"
    folder.mkdir(parents=True, exist_ok=True)
    for house in houses:
        for i, vp in enumerate(house.viewpoints):
            if vp.included:
                (folder / f"{house.scan}_{vp.image_id}.json").write_text(
                    json.dumps(bbox_record(house, i), indent=2), encoding="utf-8"
                )


def r2r_json(records: list[dict]) -> str:
    """R2R's own layout: indent 2 with ", " item separators (a space before each newline)."""
    return json.dumps(records, indent=2, separators=(", ", ": "))


def write_split(root: Path, name: str, records: list[dict]) -> None:
    _write(root / "R2R" / f"R2R_{name}.json", r2r_json(records))


def write_vocab(path: Path, tokens: list[str]) -> None:
    _write(path, "".join(f"{t}\n" for t in tokens))


def write_glove(root: Path, name: str, tokens: list[str], rng: random.Random) -> None:
    """Random (seeded) word vectors in the glove/ format: <name>_glove.npy rows aligned with
    glove/<name>_vocab.txt, whose order differs from R2R/<name>_vocab.txt as in the real
    folder. The vectors carry no meaning: they only exercise the loading path."""
    words = [t for t in tokens if t not in SPECIALS]
    rng.shuffle(words)
    ordered = list(SPECIALS) + words
    generator = np.random.default_rng(rng.getrandbits(64))
    vectors = generator.normal(0.0, 0.35, size=(len(ordered), GLOVE_DIM)).astype(np.float32)
    (root / "glove").mkdir(parents=True, exist_ok=True)
    np.save(root / "glove" / f"{name}_glove.npy", vectors, allow_pickle=False)
    write_vocab(root / "glove" / f"{name}_vocab.txt", ordered)
