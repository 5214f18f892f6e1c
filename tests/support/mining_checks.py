"""Independent checks of mined negatives against the guarantees of `altr_core.mine_negatives`.

`violations` lists every broken guarantee (an empty list means the output is valid);
`shortfalls` lists every (positive, kind) that came back with fewer negatives than requested
although more exist, found by exhaustive search. Both are written from the specification,
not from the Rust code, and are used by the tests on generated and real graphs.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from math import factorial

import altr_core
from altr.bench.reference_mining import KINDS, Negative, Positive, ScanTables, TablesCache


def violations(
    world: altr_core.World,
    positives: Sequence[Positive],
    negatives: Sequence[Negative],
    *,
    ps: int = 4,
    rw: int = 3,
    pr: int = 3,
    min_distance: float = 5.0,
    tables: TablesCache | None = None,
) -> list[str]:
    """Every guarantee the negatives break, one message each (empty when all hold)."""
    tables = tables if tables is not None else TablesCache(world)
    wanted = dict(zip(KINDS, (ps, rw, pr), strict=True))
    problems: list[str] = []
    batch_paths: dict[str, set[tuple[str, ...]]] = {}
    for scan, path in positives:
        batch_paths.setdefault(scan, set()).add(tuple(path))
    seen: set[tuple[int, str, tuple[str, ...]]] = set()
    counts: Counter[tuple[int, str]] = Counter()
    previous: tuple[int, int] | None = None
    for negative in negatives:
        i, kind, path = negative
        if kind not in wanted or not 0 <= i < len(positives):
            problems.append(f"{negative}: unknown kind or positive index")
            continue
        key = (i, KINDS.index(kind))
        if previous is not None and key < previous:
            problems.append(f"{negative}: out of order (by positive, then ps, rw, pr)")
        previous = key
        counts[i, kind] += 1
        if (i, kind, tuple(path)) in seen:
            problems.append(f"{negative}: duplicate of an earlier {kind} negative")
        seen.add((i, kind, tuple(path)))
        scan, reference = positives[i][0], list(positives[i][1])
        t = tables[scan]
        if any(v not in t.index for v in path):
            problems.append(f"{negative}: viewpoint not in scan '{scan}'")
            continue
        if kind == "ps":
            problems += _substitution_problems(negative, reference, batch_paths[scan])
        elif kind == "rw":
            problems += _walk_problems(negative, reference, t, min_distance)
        else:
            problems += _reordering_problems(negative, reference)
    for (i, kind), n in counts.items():
        if n > wanted[kind]:
            problems.append(f"positive {i}: {n} {kind} negatives, {wanted[kind]} requested")
    return problems


def _substitution_problems(negative: Negative, reference: list[str], batch: set) -> list[str]:
    path = negative[2]
    if tuple(path) not in batch:
        return [f"{negative}: PS path is not a reference path of the batch in this scan"]
    if path == reference:
        return [f"{negative}: PS path equals the positive"]
    return []


def _walk_problems(
    negative: Negative, reference: list[str], t: ScanTables, min_distance: float
) -> list[str]:
    path = [t.index[v] for v in negative[2]]
    ref = [t.index[v] for v in reference]
    problems = []
    if len(path) != len(ref):
        problems.append(f"{negative}: RW has {len(path) - 1} edges, reference {len(ref) - 1}")
    if any(not t.is_edge(a, b) for a, b in zip(path, path[1:], strict=False)):
        problems.append(f"{negative}: RW uses a move that is not an edge")
    if len(set(path)) != len(path):
        problems.append(f"{negative}: RW visits a viewpoint twice")

    def far(v: int) -> bool:
        return all(t.distances[u][v] >= min_distance for u in ref)

    forward = path[0] == ref[0] and far(path[-1])
    backward = path[-1] == ref[-1] and far(path[0])
    if not (forward or backward):
        problems.append(
            f"{negative}: RW neither starts at the reference start and ends {min_distance} m "
            "from every reference viewpoint nor ends at the goal and starts that far away"
        )
    return problems


def _reordering_problems(negative: Negative, reference: list[str]) -> list[str]:
    path = negative[2]
    if len(reference) < 4:
        return [f"{negative}: PR for a path with fewer than two interior viewpoints"]
    if len(path) != len(reference) or path[0] != reference[0] or path[-1] != reference[-1]:
        return [f"{negative}: PR does not keep the first and last viewpoint"]
    if Counter(path[1:-1]) != Counter(reference[1:-1]):
        return [f"{negative}: PR interior is not a permutation of the reference interior"]
    if path == reference:
        return [f"{negative}: PR equals the reference order"]
    return []


def available(
    t: ScanTables,
    reference: list[int],
    batch_sequences: set[tuple[int, ...]],
    min_distance: float,
    cap: int,
) -> tuple[int, int, int]:
    """How many distinct PS, RW and PR negatives exist for one positive, each counted up to
    `cap` (exhaustive search; for tests)."""
    ps = len(batch_sequences - {tuple(reference)})
    walks: set[tuple[int, ...]] = set()

    def far(v: int) -> bool:
        return all(t.distances[u][v] >= min_distance for u in reference)

    # walks rooted at either end; a backward walk is stored in output orientation
    for root, reverse in ((reference[0], False), (reference[-1], True)):
        stack = [[root]]
        while stack and len(walks) < cap:
            walk = stack.pop()
            if len(walk) == len(reference):
                oriented = tuple(walk[::-1] if reverse else walk)
                if far(walk[-1]) and list(oriented) != reference:
                    walks.add(oriented)
                continue
            stack.extend(walk + [w] for w in t.neighbours[walk[-1]] if w not in walk)
    pr = 0
    if len(reference) >= 4:
        interior = Counter(reference[1:-1])
        orders = factorial(len(reference) - 2)
        for m in interior.values():
            orders //= factorial(m)
        pr = orders - 1
    return min(ps, cap), min(len(walks), cap), min(pr, cap)


def shortfalls(
    world: altr_core.World,
    positives: Sequence[Positive],
    negatives: Sequence[Negative],
    *,
    ps: int = 4,
    rw: int = 3,
    pr: int = 3,
    min_distance: float = 5.0,
    tables: TablesCache | None = None,
) -> list[str]:
    """Every (positive, kind) with fewer negatives than min(requested, available)."""
    tables = tables if tables is not None else TablesCache(world)
    got = Counter((i, kind) for i, kind, _ in negatives)
    sequences: dict[str, set[tuple[int, ...]]] = {}
    resolved = []
    for scan, path in positives:
        indices = tuple(tables[scan].index[v] for v in path)
        sequences.setdefault(scan, set()).add(indices)
        resolved.append(list(indices))
    problems = []
    wanted = (ps, rw, pr)
    for i, (scan, _) in enumerate(positives):
        if all(got[i, k] == w for k, w in zip(KINDS, wanted, strict=True)):
            continue
        exists = available(tables[scan], resolved[i], sequences[scan], min_distance, max(wanted))
        for kind, w, e in zip(KINDS, wanted, exists, strict=True):
            if got[i, kind] < min(w, e):
                problems.append(
                    f"positive {i}: {got[i, kind]} {kind} negatives although {min(w, e)} exist"
                )
    return problems
