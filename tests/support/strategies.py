"""Hypothesis strategies shared by the tests: random connectivity files, random graphs with
batches of walks on them, and walks / episodes on a loaded world."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import altr_core


def vps(*indices: int) -> list[str]:
    """Viewpoint ids "v0", "v1", ... of the generated graphs."""
    return [f"v{i}" for i in indices]


@st.composite
def connectivity_records(draw) -> list[dict]:
    """A connectivity file: some excluded viewpoints, asymmetric unobstructed flags, integer
    coordinates (so equal-length routes and axis-aligned directions occur)."""
    n = draw(st.integers(1, 18))
    coords = st.integers(-6, 6).map(float)
    records = []
    for i in range(n):
        x, y, z = draw(coords), draw(coords), draw(st.sampled_from([0.0, 0.0, 1.0, -1.5]))
        pose = [1.0, 0, 0, x, 0, 1.0, 0, y, 0, 0, 1.0, z, 0, 0, 0, 1.0]
        flags = draw(st.lists(st.booleans(), min_size=n, max_size=n))
        records.append(
            {
                "image_id": f"vp{i:02d}x",
                "pose": pose,
                "included": draw(st.booleans()) or i == 0,
                "visible": flags,
                "unobstructed": flags,
                "height": 1.5,
            }
        )
    return records


@st.composite
def graph_and_batch(draw):
    """A random scan "s" of up to 8 viewpoints in a 12 m square (one maybe excluded) and a
    batch of walks on it, some repeated: (positions, edges, excluded, batch)."""
    n = draw(st.integers(2, 8))
    positions = [(draw(st.floats(0, 12)), draw(st.floats(0, 12)), draw(st.floats(0, 1)))
                 for _ in range(n)]
    edges = [(a, b) for a in range(n) for b in range(a + 1, n) if draw(st.booleans())]
    excluded = {draw(st.integers(0, n - 1))} if n > 3 and draw(st.booleans()) else set()
    neighbours = {i: sorted({b for a, b in edges if a == i and b not in excluded}
                            | {a for a, b in edges if b == i and a not in excluded})
                  for i in range(n) if i not in excluded}
    batch = []
    for _ in range(draw(st.integers(1, 6))):
        path = [draw(st.sampled_from(sorted(neighbours)))]
        for _ in range(draw(st.integers(0, 5))):
            options = neighbours[path[-1]]
            if not options:
                break
            path.append(draw(st.sampled_from(options)))
        batch.append(("s", vps(*path)))
    return positions, edges, excluded, batch


def _walk(draw, world: altr_core.World, scan: str, start: str, max_len: int) -> list[str]:
    """Up to `max_len` moves from `start`, each to a navigable neighbour or staying put."""
    walk = [start]
    for _ in range(draw(st.integers(0, max_len))):
        options = [n.viewpoint for n in world.navigable(scan, walk[-1])] + [walk[-1]]
        walk.append(draw(st.sampled_from(options)))
    return walk


@st.composite
def walks(draw, world: altr_core.World, max_len: int = 12):
    """(scan, walk, goal): a walk on `world` and a goal reachable from its start."""
    scan = draw(st.sampled_from(world.scans))
    ids, d = world.viewpoints(scan), world.distances(scan)
    start = draw(st.integers(0, len(ids) - 1))
    walk = _walk(draw, world, scan, ids[start], max_len)
    reachable = np.flatnonzero(np.isfinite(d[start]))
    goal = ids[int(draw(st.sampled_from(reachable.tolist())))]
    return scan, walk, goal


@st.composite
def episodes(draw, world: altr_core.World, max_len: int = 10):
    """(scan, walk, reference): a walk and the shortest path from its start to a reachable
    goal, as an agent's episode against its reference path."""
    scan = draw(st.sampled_from(world.scans))
    ids, d = world.viewpoints(scan), world.distances(scan)
    start = draw(st.integers(0, len(ids) - 1))
    reachable = np.flatnonzero(np.isfinite(d[start])).tolist()
    goal = draw(st.sampled_from(reachable))
    reference = world.shortest_path(scan, ids[start], ids[goal])
    return scan, _walk(draw, world, scan, ids[start], max_len), reference
