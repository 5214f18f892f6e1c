"""Negative path mining in plain Python, with the semantics of `altr_core.mine_negatives`.

This is the straightforward version: dicts and lists, the distance matrix of
`World.distances` as nested lists, Python's `random.Random`. It exists as the benchmark
baseline (`python -m altr.bench mining`) and as a second implementation to test the Rust one
against. It uses the same algorithm (randomised depth-first search for the random walks,
with the same hop-count pruning and expansion budget; exact enumeration of short
reorderings) but not the same random numbers, so outputs agree in their guarantees and
counts, not path for path.
"""

from __future__ import annotations

import itertools
import random
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import altr_core
from altr.negative_kinds import NEGATIVE_KINDS

KINDS = NEGATIVE_KINDS
# Same bound as altr_core (WALK_SEARCH_BUDGET in rust/altr-core/src/mining.rs).
WALK_SEARCH_BUDGET = 1 << 15
ENUMERATE_INTERIORS_UP_TO = 7

Positive = tuple[str, Sequence[str]]
Negative = tuple[int, str, list[str]]


@dataclass(frozen=True)
class ScanTables:
    """One scan as plain Python containers: ids, neighbour lists, geodesic distances."""

    scan: str
    viewpoints: list[str]
    index: dict[str, int]
    neighbours: list[list[int]]
    distances: list[list[float]]

    @classmethod
    def of(cls, world: altr_core.World, scan: str) -> ScanTables:
        viewpoints = world.viewpoints(scan)
        neighbours: list[list[int]] = [[] for _ in viewpoints]
        for a, b in world.edges(scan).tolist():
            neighbours[a].append(b)
            neighbours[b].append(a)
        return cls(
            scan=scan,
            viewpoints=viewpoints,
            index={v: i for i, v in enumerate(viewpoints)},
            neighbours=[sorted(n) for n in neighbours],
            distances=world.distances(scan).tolist(),
        )

    def is_edge(self, a: int, b: int) -> bool:
        return b in self.neighbours[a]


class TablesCache(dict[str, ScanTables]):
    """Scan tables built on first use."""

    def __init__(self, world: altr_core.World) -> None:
        super().__init__()
        self.world = world

    def __missing__(self, scan: str) -> ScanTables:
        if scan not in set(self.world.scans):
            raise KeyError(f"unknown scan '{scan}'")
        tables = self[scan] = ScanTables.of(self.world, scan)
        return tables


def resolve(tables: TablesCache, positives: Sequence[Positive]) -> list[list[int]]:
    """Viewpoint indices of every positive; KeyError / ValueError naming the first culprit."""
    resolved = []
    for i, (scan, path) in enumerate(positives):
        t = tables[scan]
        if len(path) == 0:
            raise ValueError(f"positive {i}: scan '{scan}': empty path")
        indices = []
        for v in path:
            if v not in t.index:
                raise KeyError(f"positive {i}: unknown viewpoint '{v}' in scan '{scan}'")
            indices.append(t.index[v])
        for a, b in itertools.pairwise(indices):
            if not t.is_edge(a, b):
                raise ValueError(
                    f"positive {i}: scan '{scan}': '{t.viewpoints[a]}' -> '{t.viewpoints[b]}' "
                    "is not an edge of the navigation graph"
                )
        resolved.append(indices)
    return resolved


def far_hops(t: ScanTables, reference: list[int], min_distance: float) -> list[float]:
    """Fewest edges from each viewpoint to one at least `min_distance` from every reference
    viewpoint (inf when none is reachable)."""
    hops = [float("inf")] * len(t.viewpoints)
    queue: deque[int] = deque()
    for v in range(len(t.viewpoints)):
        if all(t.distances[u][v] >= min_distance for u in reference):
            hops[v] = 0
            queue.append(v)
    while queue:
        v = queue.popleft()
        for w in t.neighbours[v]:
            if hops[w] == float("inf"):
                hops[w] = hops[v] + 1
                queue.append(w)
    return hops


def random_walk(
    t: ScanTables, root: int, edges: int, hops: list[float], rng: random.Random, accept
) -> list[int] | None:
    """Randomised DFS for a self-avoiding walk of `edges` edges from `root` ending where
    hops == 0 and accepted by `accept`; None when exhausted or over budget."""
    if hops[root] > edges:
        return None
    if edges == 0:
        return [root] if accept([root]) else None

    def continuations(here: int, walk: list[int]) -> list[int]:
        left = edges - len(walk)
        options = [w for w in t.neighbours[here] if w not in walk and hops[w] <= left]
        rng.shuffle(options)
        return options

    walk = [root]
    pending = [continuations(root, walk)]
    budget = WALK_SEARCH_BUDGET
    while walk:
        if not pending[-1]:
            walk.pop()
            pending.pop()
            continue
        if budget == 0:
            return None
        budget -= 1
        nxt = pending[-1].pop()
        walk.append(nxt)
        if len(walk) == edges + 1:
            if accept(walk):
                return list(walk)
            walk.pop()
            continue
        pending.append(continuations(nxt, walk))
    return None


def random_walks(
    t: ScanTables, reference: list[int], wanted: int, min_distance: float, rng: random.Random
) -> list[list[int]]:
    found: list[list[int]] = []
    if wanted == 0:
        return found
    edges = len(reference) - 1
    hops = far_hops(t, reference, min_distance)
    alive = {"forward": True, "backward": True}
    while len(found) < wanted and any(alive.values()):
        order = ["forward", "backward"]
        rng.shuffle(order)
        got = None
        for direction in order:
            if not alive[direction]:
                continue
            root = reference[0] if direction == "forward" else reference[-1]

            def oriented(walk: list[int], direction: str = direction) -> list[int]:
                return list(walk) if direction == "forward" else walk[::-1]

            walk = random_walk(
                t, root, edges, hops, rng,
                lambda w, o=oriented: o(w) != reference and o(w) not in found,
            )
            if walk is None:
                alive[direction] = False
            else:
                got = oriented(walk)
                break
        if got is None:
            break
        found.append(got)
    return found


def partial_reorderings(reference: list[int], wanted: int, rng: random.Random) -> list[list[int]]:
    if wanted == 0 or len(reference) < 4:
        return []
    interior = reference[1:-1]
    ends = reference[0], reference[-1]
    if len(interior) <= ENUMERATE_INTERIORS_UP_TO:
        others = sorted(set(itertools.permutations(interior)) - {tuple(interior)})
        chosen = rng.sample(others, min(wanted, len(others)))
    else:
        seen = {tuple(interior)}
        chosen = []
        for _ in range(64 + 8 * wanted):
            if len(chosen) == wanted:
                break
            order = list(interior)
            rng.shuffle(order)
            if tuple(order) not in seen:
                seen.add(tuple(order))
                chosen.append(tuple(order))
    return [[ends[0], *order, ends[1]] for order in chosen]


def mine_negatives_reference(
    world: altr_core.World,
    positives: Sequence[Positive],
    *,
    ps: int = 4,
    rw: int = 3,
    pr: int = 3,
    min_distance: float = 5.0,
    seed: int = 0,
) -> list[Negative]:
    """Same contract as `altr_core.mine_negatives` (single-threaded)."""
    for name, value in (("ps", ps), ("rw", rw), ("pr", pr)):
        if value < 0:
            raise ValueError(f"{name} must be >= 0, got {value}")
    if not (min_distance >= 0 and min_distance != float("inf")):
        raise ValueError(f"min_distance must be a finite number of metres >= 0, got {min_distance}")
    tables = TablesCache(world)
    resolved = resolve(tables, positives)
    # distinct sequences per scan, first occurrence first
    sequences: dict[str, list[tuple[int, ...]]] = {}
    for (scan, _), path in zip(positives, resolved, strict=True):
        group = sequences.setdefault(scan, [])
        if tuple(path) not in group:
            group.append(tuple(path))
    out: list[Negative] = []
    for i, ((scan, _), path) in enumerate(zip(positives, resolved, strict=True)):
        t = tables[scan]
        rngs = [random.Random(seed * 2**40 + 4 * i + k) for k in range(3)]
        others = [list(s) for s in sequences[scan] if list(s) != path]
        mined = (
            rngs[0].sample(others, min(ps, len(others))),
            random_walks(t, path, rw, min_distance, rngs[1]),
            partial_reorderings(path, pr, rngs[2]),
        )
        for kind, paths in zip(KINDS, mined, strict=True):
            out.extend((i, kind, [t.viewpoints[v] for v in p]) for p in paths)
    return out
