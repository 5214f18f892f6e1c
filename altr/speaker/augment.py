"""Speaker data augmentation as Fried et al. (2018) made it: sample new paths in the train
houses and let a trained speaker write one instruction for each, in the R2R JSON format.

Paths (`sample_paths`): shortest paths (the graph core's `World.shortest_path`) of 4-6 edges
and at least 5 m (geodesic), in the train split's houses, whose start/goal pair is not a
train path's in either direction (a reversed train path walks the same viewpoints). Choices
Fried et al. leave open: the ordered viewpoint pairs of all train houses are visited in one
uniformly random order and the first `size` that qualify are kept, so the sample is uniform
over the qualifying pairs, without repeats, and a `size` beyond their number is an error that
says how many there are (rather than a rejection loop that never ends); the start heading is
uniform in [0, 2 pi), as R2R's. One PCG64 stream seeded with `seed` draws the order, then the
headings, so a seed gives the same paths.

Each item has the fields of R2R_train.json (distance, scan, path_id, path, heading,
instructions = [the generated text]) plus `speaker_logprob` (the total log-probability of the
instruction under the speaker) and `speaker_tokens` (its words). path_ids continue after the
largest of the data directory's splits, so they collide with none.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import altr_core

MIN_EDGES, MAX_EDGES = 4, 6
MIN_DISTANCE = 5.0


@dataclass(frozen=True)
class SampledPath:
    scan: str
    path: list[str]
    heading: float
    distance: float


def taken_pairs(records: Iterable[Any]) -> set[tuple[str, str, str]]:
    """(scan, start, goal) of every path of `records`, in both directions."""
    out: set[tuple[str, str, str]] = set()
    for r in records:
        out.add((r.scan, r.path[0], r.path[-1]))
        out.add((r.scan, r.path[-1], r.path[0]))
    return out


def sample_paths(world: altr_core.World, scans: Sequence[str], taken: set[tuple[str, str, str]], size: int,
                 seed: int, *, min_edges: int = MIN_EDGES, max_edges: int = MAX_EDGES,
                 min_distance: float = MIN_DISTANCE) -> list[SampledPath]:
    """`size` distinct qualifying paths (see the module docstring), deterministic in `seed`."""
    if size < 0:
        raise ValueError(f"size must be >= 0, got {size}")
    scans = sorted(set(scans))
    if not scans:
        raise ValueError("sample_paths: no houses to sample from")
    names = [world.viewpoints(s) for s in scans]
    counts = np.array([len(n) for n in names], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts * counts)])  # pair (s, g) of house h: offsets[h] + s n + g
    # Cheap filters first, vectorised over every pair: a distinct goal at least min_distance away.
    geodesic = np.concatenate([world.distances(s).ravel() for s in scans])
    rng = np.random.Generator(np.random.PCG64(seed))
    order = rng.permutation(int(offsets[-1]))
    house = np.searchsorted(offsets, order, side="right") - 1
    start, goal = np.divmod(order - offsets[house], counts[house])
    d = geodesic[order]
    far = (start != goal) & np.isfinite(d) & (d >= min_distance)
    picked: list[tuple[int, list[str], float]] = []
    for h, s, g, dist in zip(house[far].tolist(), start[far].tolist(), goal[far].tolist(), d[far].tolist(),
                             strict=True):
        if len(picked) == size:
            break
        key = (scans[h], names[h][s], names[h][g])
        if key in taken:
            continue
        path = world.shortest_path(*key)
        if min_edges <= len(path) - 1 <= max_edges:
            picked.append((h, path, dist))
    if len(picked) < size:
        raise ValueError(f"sample_paths: only {len(picked)} qualifying paths exist ({min_edges}-{max_edges} edges, "
                         f">= {min_distance} m, not in train) in {len(scans)} houses; asked for {size}")
    headings = rng.uniform(0.0, 2.0 * math.pi, size=len(picked))
    return [SampledPath(scans[h], path, float(heading), dist)
            for (h, path, dist), heading in zip(picked, headings, strict=True)]


def next_path_id(data: Any) -> int:
    """One past the largest path_id of any split of the data directory."""
    ids = [r.path_id for name in data.split_names() for r in data.split(name)]
    return max(ids, default=-1) + 1


def augment(run_dir: str | Path, data_dir: str | Path, out: str | Path, size: int, *, seed: int = 0,
            beam: int = 1, device: str = "cpu") -> dict[str, Any]:
    """Sample `size` paths in the train houses, write one instruction each with the speaker of
    `run_dir`, and save them to `out` (R2R JSON); returns a summary."""
    from altr.data import DataDir
    from altr.speaker.inference import generate, load_speaker, open_inputs
    from altr.training import torch_threads

    if size < 1:
        raise ValueError(f"--size must be at least 1, got {size}")
    if beam < 1:
        raise ValueError(f"--beam must be at least 1, got {beam}")
    out = Path(out)
    if out.is_dir():  # checked before the work, not found at the final rename
        raise ValueError(f"--out {out} is a directory; give the path of the JSON file to write")
    started = time.perf_counter()
    model, cfg, vocab = load_speaker(run_dir, device)
    data = DataDir(data_dir)
    train = data.split("train")
    scans = sorted({r.scan for r in train})
    paths = sample_paths(data.world, scans, taken_pairs(train), size, seed)
    inputs = open_inputs(data, cfg, vocab, scans)
    # The speaker's thread count (1): torch's default of one thread per core runs ~7x slower
    # as soon as another process shares the cores.
    with torch_threads(cfg.threads):
        generated = generate(model, inputs, paths, beam=beam, max_len=cfg.max_decode_len, decode_unk=cfg.decode_unk)
    first = next_path_id(data)
    items = [{"distance": round(p.distance, 2), "scan": p.scan, "path_id": first + i, "path": p.path,
              "heading": p.heading, "instructions": [g.text], "speaker_logprob": g.log_prob,
              "speaker_tokens": g.words}
             for i, (p, g) in enumerate(zip(paths, generated, strict=True))]
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(items))
    tmp.replace(out)
    return {"out": str(out), "size": len(items), "seed": seed, "beam": beam, "houses": len(scans),
            "first_path_id": first, "mean_logprob": float(np.mean([g.log_prob for g in generated])),
            "mean_words": float(np.mean([len(g.words) for g in generated])),
            "wall_s": time.perf_counter() - started}
