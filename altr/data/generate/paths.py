"""Sampling R2R-like paths in the generated houses: shortest paths of 4-6 edges and at least
5 m, with hop counts balanced like R2R's (about a third each)."""

from __future__ import annotations

import math
import random

import numpy as np

MIN_EDGES, MAX_EDGES = 4, 6
MIN_DISTANCE = 5.0
MAX_DISTANCE = 22.0


def sample_paths(
    rng: random.Random, world, scan: str, count: int, taken: set[tuple[str, str]]
) -> list[list[str]]:
    """`count` distinct shortest paths in `scan` whose (start, goal) pair, in either
    direction, is not in `taken` (updated in place). Raises when the house has too few."""
    if count == 0:
        return []
    names = world.viewpoints(scan)
    dist = world.distances(scan)
    ok = np.isfinite(dist) & (dist >= MIN_DISTANCE) & (dist <= MAX_DISTANCE)
    candidates = [tuple(pair) for pair in np.argwhere(ok).tolist()]
    rng.shuffle(candidates)
    quota = math.ceil(count / (MAX_EDGES - MIN_EDGES + 1))
    per_length: dict[int, int] = {}
    out: list[list[str]] = []
    spare: list[list[str]] = []
    for s, g in candidates:
        if len(out) == count:
            break
        key = (names[s], names[g])
        if key in taken:
            continue
        path = world.shortest_path(scan, names[s], names[g])
        edges = len(path) - 1
        if not MIN_EDGES <= edges <= MAX_EDGES:
            continue
        taken.update({key, (key[1], key[0])})
        if per_length.get(edges, 0) >= quota:
            spare.append(path)
            continue
        per_length[edges] = per_length.get(edges, 0) + 1
        out.append(path)
    need = count - len(out)
    out.extend(spare[:need])
    for path in spare[need:]:
        taken.discard((path[0], path[-1]))
        taken.discard((path[-1], path[0]))
    if len(out) < count:
        raise RuntimeError(f"house {scan} has only {len(out)} usable paths, {count} were asked for")
    return out


def path_length(world, scan: str, path: list[str], index: dict[str, int]) -> float:
    dist = world.distances(scan)
    return float(sum(dist[index[a], index[b]] for a, b in zip(path, path[1:], strict=False)))
