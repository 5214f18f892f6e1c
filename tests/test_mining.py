"""`altr_core.mine_negatives` on generated graphs: every guarantee (checked by the independent
tests/support/mining_checks.py), counts short only when exhaustive search finds nothing more, the
pure-Python reference agreeing on counts, determinism, and every bad input."""

from __future__ import annotations

import json
import math
import sys
import tempfile
import threading
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.mining_checks import shortfalls, violations
from support.strategies import graph_and_batch, vps

import altr_core
from altr.bench.reference_mining import TablesCache, mine_negatives_reference


def write_scan(directory: Path, scan: str, positions, edges, excluded=()) -> None:
    """One connectivity file in the Matterport3D format (viewpoints "v0", "v1", ...)."""
    n = len(positions)
    open_pairs = {(a, b) for a, b in edges} | {(b, a) for a, b in edges}
    records = []
    for i, (x, y, z) in enumerate(positions):
        pose = [1.0, 0.0, 0.0, x, 0.0, 1.0, 0.0, y, 0.0, 0.0, 1.0, z, 0.0, 0.0, 0.0, 1.0]
        flags = [(i, j) in open_pairs for j in range(n)]
        records.append({"image_id": f"v{i}", "pose": pose, "included": i not in excluded,
                        "visible": flags, "unobstructed": flags, "height": 1.5})
    (directory / f"{scan}_connectivity.json").write_text(json.dumps(records))


def grid_scan(directory: Path, scan: str, width: int, height: int, spacing: float) -> None:
    positions = [(x * spacing, y * spacing, 0.0) for y in range(height) for x in range(width)]
    edges = [(y * width + x, y * width + x + 1) for y in range(height) for x in range(width - 1)]
    edges += [(y * width + x, (y + 1) * width + x) for y in range(height - 1) for x in range(width)]
    write_scan(directory, scan, positions, edges)


@pytest.fixture(scope="module")
def grids():
    """Scans "small" (4 x 2, 3 m), "grid" (8 x 8, 2 m) and "pair" (two viewpoints 1 m apart)."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        grid_scan(root, "small", 4, 2, 3.0)
        grid_scan(root, "grid", 8, 8, 2.0)
        write_scan(root, "pair", [(0, 0, 0), (1, 0, 0)], [(0, 1)])
        yield altr_core.load_world(root)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=graph_and_batch(), seed=st.integers(0, 2**64 - 1),
       min_distance=st.one_of(st.just(5.0), st.floats(0, 8)),
       wanted=st.tuples(st.integers(0, 4), st.integers(0, 4), st.integers(0, 4)))
def test_every_guarantee_holds_and_counts_fall_short_only_when_impossible(
        case, seed, min_distance, wanted):
    positions, edges, excluded, batch = case
    ps, rw, pr = wanted
    with tempfile.TemporaryDirectory() as tmp:
        write_scan(Path(tmp), "s", positions, edges, excluded)
        world = altr_core.load_world(tmp)
    tables = TablesCache(world)
    args = dict(ps=ps, rw=rw, pr=pr, min_distance=min_distance)
    mined = altr_core.mine_negatives(world, batch, seed=seed, **args)
    assert violations(world, batch, mined, tables=tables, **args) == []
    assert shortfalls(world, batch, mined, tables=tables, **args) == []
    # the pure-Python reference meets the same contract, so it returns the same counts
    reference = mine_negatives_reference(world, batch, seed=seed % 1000, **args)
    assert violations(world, batch, reference, tables=tables, **args) == []
    assert sorted((i, k) for i, k, _ in reference) == sorted((i, k) for i, k, _ in mined)


def test_seeded_output_is_pinned(grids):
    # The same batch, seed and graph as the Rust test `seeded_output_is_pinned`: the binding
    # must return exactly the core's pinned negatives (indices written as viewpoint ids).
    batch = [("small", vps(0, 1, 2, 3)), ("small", vps(4, 5, 6)), ("small", vps(7, 3, 2, 6, 5))]
    pinned = [
        (0, "ps", vps(4, 5, 6)), (0, "ps", vps(7, 3, 2, 6, 5)), (0, "pr", vps(0, 2, 1, 3)),
        (1, "ps", vps(7, 3, 2, 6, 5)), (1, "ps", vps(0, 1, 2, 3)),
        (1, "rw", vps(3, 7, 6)), (1, "rw", vps(3, 2, 6)),
        (2, "ps", vps(4, 5, 6)), (2, "ps", vps(0, 1, 2, 3)),
        (2, "rw", vps(7, 6, 2, 1, 0)), (2, "rw", vps(0, 1, 2, 6, 5)), (2, "rw", vps(7, 3, 2, 1, 0)),
        (2, "pr", vps(7, 3, 6, 2, 5)), (2, "pr", vps(7, 2, 3, 6, 5)), (2, "pr", vps(7, 2, 6, 3, 5)),
    ]
    assert altr_core.mine_negatives(grids, batch, seed=11) == pinned


def grid_batch(count: int) -> list[tuple[str, list[str]]]:
    """Straight and L-shaped walks of four edges on the 8 x 8 grid."""
    batch = []
    for k in range(count):
        row, col = k % 8, (k // 8) % 4
        start = 8 * row + col
        path = [start, start + 1, start + 2, start + 3]
        path.append(path[-1] + 8 if row < 7 and k % 2 else path[-1] + 1)
        batch.append(("grid", vps(*path)))
    return batch


def test_thread_count_does_not_change_the_output(grids):
    batch = grid_batch(64)
    runs = [altr_core.mine_negatives(grids, batch, seed=5, threads=t) for t in (1, 2, 4)]
    assert runs[0] == runs[1] == runs[2]
    assert runs[0] == altr_core.mine_negatives(grids, batch, seed=5)


def test_same_seed_repeats_and_different_seeds_differ(grids):
    batch = grid_batch(16)
    first = altr_core.mine_negatives(grids, batch, seed=1)
    assert altr_core.mine_negatives(grids, batch, seed=1) == first
    for seed in (2, 3, 2**64 - 1):
        assert altr_core.mine_negatives(grids, batch, seed=seed) != first


def test_a_generous_graph_gives_full_counts(grids):
    batch = grid_batch(24)
    arrays = altr_core.mine_negatives_arrays(grids, batch)
    assert arrays.counts.tolist() == [[4, 3, 3]] * 24
    assert violations(grids, batch, altr_core.mine_negatives(grids, batch)) == []


def test_a_tiny_scan_gives_fewer_negatives_and_says_how_many(grids):
    # two viewpoints 1 m apart: nothing is 5 m away and there is no interior to reorder
    batch = [("pair", vps(0, 1)), ("pair", vps(0)), ("pair", vps(1, 0))]
    arrays = altr_core.mine_negatives_arrays(grids, batch)
    assert arrays.counts.tolist() == [[2, 0, 0]] * 3
    mined = altr_core.mine_negatives(grids, batch)
    assert violations(grids, batch, mined) == []
    assert shortfalls(grids, batch, mined) == []


def test_random_walks_fail_the_success_test_from_their_anchor(grids):
    # forward walks end >= min_distance from the goal; backward walks start that far from the
    # reference start, so neither can be confused with the reference by its far end
    batch = grid_batch(24)
    d = grids.distances("grid")
    index = {v: i for i, v in enumerate(grids.viewpoints("grid"))}
    for i, _, path in altr_core.mine_negatives(grids, batch, rw=3, ps=0, pr=0):
        start, goal = batch[i][1][0], batch[i][1][-1]
        if path[0] == start:
            assert d[index[goal], index[path[-1]]] >= 5.0 > 3.0
        else:
            assert path[-1] == goal and d[index[start], index[path[0]]] >= 5.0


def test_asking_for_one_kind_leaves_the_other_kinds_unchanged(grids):
    batch = grid_batch(16)
    full = altr_core.mine_negatives(grids, batch, seed=9)
    without_ps = altr_core.mine_negatives(grids, batch, seed=9, ps=0)
    assert [n for n in full if n[1] != "ps"] == without_ps


def test_arrays_variant_matches_the_list_variant(grids):
    batch = grid_batch(20)
    listed = altr_core.mine_negatives(grids, batch, seed=4, ps=2, rw=1, pr=3)
    arrays = altr_core.mine_negatives_arrays(grids, batch, seed=4, ps=2, rw=1, pr=3)
    kinds = altr_core.MinedNegativeArrays.KINDS
    assert len(arrays) == len(listed)
    assert list(zip(arrays.positive_index.tolist(), [kinds[k] for k in arrays.kind.tolist()],
                    arrays.paths, strict=True)) == listed
    assert arrays.counts.shape == (20, 3) and arrays.counts.sum() == len(listed)


def bipartite_trap(directory: Path, scan: str) -> None:
    """A complete bipartite graph (sides v0-v7 and v8-v17) within 1 m of the origin, except v16
    and v17, 20 m away. A walk with an even number of edges from side A ends on side A, never
    far, but the hop-count pruning cannot see parity: every random-walk search for
    `TRAP_PATH` spends its whole expansion budget and finds nothing (no output to build)."""
    side = 8
    positions = [(math.cos(i) * 0.5, math.sin(i) * 0.5, 0.0) for i in range(2 * side)]
    positions += [(20.0, 0.0, 0.0), (0.0, 20.0, 0.0)]
    edges = [(a, b) for a in range(side) for b in range(side, 2 * side + 2)]
    write_scan(directory, scan, positions, edges)


TRAP_PATH = vps(0, 8, 1, 9, 2, 10, 3, 11, 4)


@pytest.fixture(scope="module")
def trap():
    with tempfile.TemporaryDirectory() as tmp:
        bipartite_trap(Path(tmp), "trap")
        yield altr_core.load_world(tmp)


def mine_the_trap(world) -> list:
    """About 0.3 s of native work (200 exhausted searches) with an empty result."""
    return altr_core.mine_negatives(world, [("trap", TRAP_PATH)] * 200, ps=0, rw=1, pr=0,
                                    threads=1)


# Longer than any test runs: CPython then never takes the GIL from a thread that holds it; a
# thread only lets others run when it releases the GIL itself (a blocking wait, py.detach).
NO_FORCED_SWITCH_S = 1000.0


def steps_during_calls(call, attempts: int) -> list[int]:
    """Calls `call` up to `attempts` times in a worker thread while this thread counts steps of
    a loop that needs the GIL (one step per 1 ms wait); returns, per call, the steps counted
    between just before and just after it, stopping after the first call with any.

    Deterministic when the call holds the GIL: with forced switches turned off, this thread
    can only run while the worker waits or releases the GIL, and between reading the counter
    before and after a call that holds it the worker does neither, so every entry is exactly
    0 (whatever the machine's speed or load). A call that releases the GIL lets this thread
    step for as long as the native work lasts, so one call in `attempts` with a step is all it
    takes to pass; no clock decides anything."""
    steps = 0
    per_call: list[int] = []
    finished = threading.Event()

    def work() -> None:
        for _ in range(attempts):
            before = steps
            call()
            per_call.append(steps - before)
            if per_call[-1] > 0:
                break
        finished.set()

    switch_interval = sys.getswitchinterval()
    sys.setswitchinterval(NO_FORCED_SWITCH_S)
    try:
        worker = threading.Thread(target=work)
        worker.start()
        while not finished.wait(0.001):  # the wait releases the GIL, so the worker can return
            steps += 1
        worker.join()
    finally:
        sys.setswitchinterval(switch_interval)
    return per_call


def test_mining_releases_the_gil(trap):
    assert mine_the_trap(trap) == []
    per_call = steps_during_calls(lambda: mine_the_trap(trap), attempts=10)
    assert per_call[-1] > 0, per_call


def test_the_gil_check_reports_a_call_that_holds_the_gil():
    # sum(range(n)) runs in C without releasing the GIL, like a binding that forgot to: the
    # check must count no step during any call, or passing it would prove nothing.
    per_call = steps_during_calls(lambda: sum(range(10**6)), attempts=10)
    assert per_call == [0] * 10


# altr_core's cap on the negatives of one kind per positive (mining::MAX_NEGATIVES_PER_KIND).
MAX_PER_KIND = 1000


def snake(length: int) -> list[str]:
    """A walk through the 8 x 8 grid row by row, alternating direction."""
    return vps(*[8 * (k // 8) + (k % 8 if k // 8 % 2 == 0 else 7 - k % 8) for k in range(length)])


@pytest.mark.parametrize("huge", [10**12, 2**63 - 1])
def test_huge_counts_return_at_most_what_is_feasible(grids, huge):
    # These used to abort the interpreter (an allocation of `pr` slots) or hang.
    batch = [("grid", snake(16)), ("grid", snake(30)), ("grid", vps(0, 1, 2, 3, 11))]
    arrays = altr_core.mine_negatives_arrays(grids, batch, ps=huge, rw=huge, pr=huge)
    counts = arrays.counts.tolist()
    assert counts[0] == [2, MAX_PER_KIND, MAX_PER_KIND]  # 15-edge walks and 14! orders abound
    assert counts[1][0] == 2 and counts[1][2] == MAX_PER_KIND
    assert counts[2][0] == 2 and counts[2][2] == 5  # 3! - 1 orders
    for kind in ("ps", "rw", "pr"):
        wanted = {"ps": 0, "rw": 0, "pr": 0, kind: huge}
        one_kind = altr_core.mine_negatives(grids, batch, **wanted)
        assert violations(grids, batch, one_kind, **wanted) == []
        code = altr_core.MinedNegativeArrays.KINDS.index(kind)
        assert len(one_kind) == arrays.counts[:, code].sum()


@pytest.mark.parametrize(
    ("positives", "kwargs", "error", "culprit"),
    [
        ([("nowhere", vps(0))], {}, KeyError, "'nowhere'"),
        ([("grid", vps(0)), ("grid", ["v0", "nope"])], {}, KeyError, "positive 1.*'nope'"),
        ([("grid", vps(0)), ("grid", [])], {}, ValueError, "positive 1.*empty path"),
        ([("grid", vps(0, 2))], {}, ValueError, "positive 0.*'v0' -> 'v2'"),
        ([("grid", vps(0, 0, 1))], {}, ValueError, "'v0' -> 'v0'"),
        ([("grid", vps(0))], {"ps": -1}, ValueError, "ps must be >= 0"),
        ([("grid", vps(0))], {"min_distance": math.nan}, ValueError, "min_distance"),
        ([("grid", vps(0))], {"min_distance": -1.0}, ValueError, "min_distance"),
        ([("grid", vps(0))], {"threads": 0}, ValueError, "threads.*got 0"),
        ([("grid", vps(0))], {"threads": 100_000}, ValueError, "threads.*got 100000"),
        ([("grid", vps(0))], {"seed": -1}, ValueError, "seed"),
        ([("grid", vps(0)), "grid"], {}, TypeError, r"positives\[1\]"),
        ([("grid", "v0")], {}, TypeError, r"positives\[0\]"),
    ],
)
def test_bad_input_raises_naming_the_culprit(grids, positives, kwargs, error, culprit):
    with pytest.raises(error, match=culprit):
        altr_core.mine_negatives(grids, positives, **kwargs)
    with pytest.raises(error, match=culprit):
        altr_core.mine_negatives_arrays(grids, positives, **kwargs)


def test_the_reference_rejects_the_same_bad_input(grids):
    with pytest.raises(KeyError, match="'nope'"):
        mine_negatives_reference(grids, [("grid", ["v0", "nope"])])
    with pytest.raises(ValueError, match="'v0' -> 'v2'"):
        mine_negatives_reference(grids, [("grid", vps(0, 2))])
    with pytest.raises(ValueError, match="empty path"):
        mine_negatives_reference(grids, [("grid", [])])


def test_the_checker_catches_broken_negatives(grids):
    # the checker is only useful if it fails on each kind of violation
    batch = [("grid", vps(0, 1, 2, 3)), ("grid", vps(9, 10, 11))]
    bad = {
        "ps equal to positive": (0, "ps", vps(0, 1, 2, 3)),
        "ps not in batch": (0, "ps", vps(8, 9, 10)),
        "rw with a jump": (0, "rw", vps(0, 1, 2, 20)),
        "rw too short": (0, "rw", vps(0, 8, 16)),
        "rw ends near": (0, "rw", vps(0, 8, 9, 10)),
        "rw revisits": (1, "rw", vps(9, 1, 9)),
        "pr moves an end": (0, "pr", vps(1, 0, 2, 3)),
        "pr equal to positive": (0, "pr", vps(0, 1, 2, 3)),
        "pr for a short path": (1, "pr", vps(9, 10, 11)),
    }
    for name, negative in bad.items():
        assert violations(grids, batch, [negative]), name
    assert violations(grids, batch, [(0, "rw", vps(0, 8, 16, 24)), (0, "ps", vps(9, 10, 11))])
    assert violations(grids, batch, [(0, "pr", vps(0, 2, 1, 3))] * 2)
    assert shortfalls(grids, batch, [], ps=1, rw=0, pr=0)
