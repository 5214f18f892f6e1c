"""Summary statistics of a data directory in the R2R layout (real or generated), to compare
an embedded world with R2R:

    python -m altr.data.generate.stats /path/to/generated [/path/to/real]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from altr.data.vocab import tokenize


def graph_stats(root: Path) -> dict[str, float]:
    nodes, degrees, lengths, floors = [], [], [], []
    for path in sorted((root / "connectivity").glob("*_connectivity.json")):
        records = json.loads(path.read_text())
        included = np.array([r["included"] for r in records])
        adjacency = np.array([r["unobstructed"] for r in records]) & included[:, None] & included[None, :]
        adjacency |= adjacency.T
        xyz = np.array([[r["pose"][3], r["pose"][7], r["pose"][11]] for r in records])
        nodes.append(int(included.sum()))
        degrees.extend(adjacency.sum(axis=1)[included].tolist())
        i, j = np.nonzero(np.triu(adjacency))
        lengths.extend(np.linalg.norm(xyz[i] - xyz[j], axis=1).tolist())
        ground = xyz[included, 2] - np.array([r["height"] for r in records])[included]
        # Storeys: ground levels carrying at least 5 viewpoints (stair landings do not count).
        _, per_level = np.unique(np.round(ground / 1.0), return_counts=True)
        floors.append(int((per_level >= 5).sum()))
    return {
        "houses": len(nodes),
        "nodes/house": float(np.mean(nodes)),
        "degree": float(np.mean(degrees)),
        "edge m": float(np.mean(lengths)),
        "levels/house": float(np.mean(floors)),
    }


def split_stats(root: Path, name: str) -> dict[str, float]:
    records = json.loads((root / "R2R" / f"R2R_{name}.json").read_text())
    tokens = [len(tokenize(t)) for r in records for t in r["instructions"]]
    out = {
        "paths": len(records),
        "instr/path": float(np.mean([len(r["instructions"]) for r in records])),
        "tokens": float(np.mean(tokens)),
        "scans": len({r["scan"] for r in records}),
    }
    if name != "test":
        edges = np.array([len(r["path"]) - 1 for r in records])
        out["edges"] = float(edges.mean())
        for k in (4, 5, 6):
            out[f"{k} edges %"] = float(100 * np.mean(edges == k))
        out["distance m"] = float(np.mean([r["distance"] for r in records]))
    return out


def bbox_stats(root: Path, limit: int = 3000) -> dict[str, float]:
    files = sorted((root / "REVERIE" / "BBox").glob("*.json"))
    step = max(1, len(files) // limit)
    per_vp, views, names = [], [], set()
    for path in files[::step]:
        (objects,) = json.loads(path.read_text()).values()
        per_vp.append(len(objects))
        for obj in objects.values():
            views.append(len(obj["visible_pos"]))
            names.add(obj["name"])
    return {"objects/vp": float(np.mean(per_vp)), "views/object": float(np.mean(views)),
            "names (sample)": len(names)}


def vocab_size(root: Path) -> int:
    return sum(1 for line in (root / "R2R" / "train_vocab.txt").read_text().splitlines() if line)


def summary(root: Path) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {"graph": graph_stats(root), "bbox": bbox_stats(root), "vocab": {"train vocab": vocab_size(root)}}
    for name in ("train", "val_seen", "val_unseen", "test"):
        out[name] = split_stats(root, name)
    return out


def main(argv: list[str]) -> None:
    roots = [Path(a) for a in argv] or []
    if not roots:
        raise SystemExit("usage: python -m altr.data.generate.stats DIR [DIR ...]")
    tables = [summary(r) for r in roots]
    print("| statistic | " + " | ".join(str(r) for r in roots) + " |")
    print("|---|" + "---|" * len(roots))
    for section in tables[0]:
        for key in tables[0][section]:
            cells = []
            for table in tables:
                value = table.get(section, {}).get(key, "")
                cells.append(f"{value:.2f}" if isinstance(value, float) else str(value))
            print(f"| {section}: {key} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
