"""Navigation graphs of altr_core against an independent reading of the connectivity files and
networkx Dijkstra: hypothesis-generated files in the real format, and all 90 real scans."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.strategies import connectivity_records

import altr_core
from altr_core._native import _bench_all_pairs_checksum


def parse_connectivity(path: Path) -> tuple[list[str], np.ndarray, list[tuple[int, int]]]:
    """The official graph rule, read in plain Python: included viewpoints in file order, an
    undirected edge i-j when either lists the other as unobstructed (both included)."""
    records = json.loads(path.read_text())
    keep = [i for i, r in enumerate(records) if r["included"]]
    local = {i: k for k, i in enumerate(keep)}
    ids = [records[i]["image_id"] for i in keep]
    positions = np.array([[records[i]["pose"][j] for j in (3, 7, 11)] for i in keep]).reshape(-1, 3)
    edges = set()
    for i in keep:
        for j, open_ in enumerate(records[i]["unobstructed"]):
            if open_ and j != i and records[j]["included"]:
                a, b = local[i], local[j]
                edges.add((min(a, b), max(a, b)))
    return ids, positions, sorted(edges)


def networkx_graph(positions: np.ndarray, edges: list[tuple[int, int]]) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(range(len(positions)))
    for a, b in edges:
        g.add_edge(a, b, weight=float(np.linalg.norm(positions[a] - positions[b])))
    return g


def networkx_distances(g: nx.Graph) -> np.ndarray:
    n = g.number_of_nodes()
    d = np.full((n, n), np.inf)
    for source, row in nx.all_pairs_dijkstra_path_length(g):
        for target, value in row.items():
            d[source, target] = value
    return d


def write_scan(directory: Path, scan: str, records: list[dict]) -> Path:
    path = directory / f"{scan}_connectivity.json"
    path.write_text(json.dumps(records))
    return path


def check_against_networkx(world: altr_core.World, scan: str, path: Path) -> None:
    ids, positions, edges = parse_connectivity(path)
    assert world.viewpoints(scan) == ids
    np.testing.assert_array_equal(world.positions(scan), positions)
    assert [tuple(e) for e in world.edges(scan).tolist()] == edges
    want = networkx_distances(networkx_graph(positions, edges))
    got = world.distances(scan)
    assert got.shape == want.shape
    np.testing.assert_array_equal(np.isinf(got), np.isinf(want))
    np.testing.assert_allclose(
        got[np.isfinite(want)], want[np.isfinite(want)], rtol=1e-12, atol=1e-12
    )


def check_shortest_path(world: altr_core.World, scan: str, start: int, goal: int) -> None:
    ids, d = world.viewpoints(scan), world.distances(scan)
    if math.isinf(d[start, goal]):
        with pytest.raises(ValueError, match="not reachable"):
            world.shortest_path(scan, ids[start], ids[goal])
        return
    path = world.shortest_path(scan, ids[start], ids[goal])
    assert path[0] == ids[start] and path[-1] == ids[goal]
    assert world.is_walk(scan, path)
    assert world.path_length(scan, path) == pytest.approx(d[start, goal], rel=1e-12, abs=1e-12)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(records=connectivity_records(), data=st.data())
def test_generated_graphs_match_networkx_dijkstra(records, data):
    with tempfile.TemporaryDirectory() as tmp:
        path = write_scan(Path(tmp), "gen", records)
        world = altr_core.load_world(tmp)
        assert world.scans == ["gen"]
        check_against_networkx(world, "gen", path)
        n = len(world.viewpoints("gen"))
        for _ in range(3):
            start, goal = data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, n - 1))
            check_shortest_path(world, "gen", start, goal)
        d = world.distances("gen")
        assert _bench_all_pairs_checksum(world) == pytest.approx(float(d[np.isfinite(d)].sum()))


def test_real_graphs_match_networkx_dijkstra(real_data_dir, real_world):
    connectivity = real_data_dir / "connectivity"
    scans = [line.strip() for line in (connectivity / "scans.txt").read_text().split() if line]
    assert sorted(scans) == real_world.scans and len(scans) == 90
    total_nodes, isolated = 0, 0
    for scan in real_world.scans:
        check_against_networkx(real_world, scan, connectivity / f"{scan}_connectivity.json")
        d = real_world.distances(scan)
        total_nodes += len(d)
        isolated += int(np.sum(np.isinf(d).sum(axis=1) == len(d) - 1)) if len(d) > 1 else 0
    assert total_nodes == 10567
    assert isolated == 8


def test_real_shortest_paths_are_walks_of_geodesic_length(real_world):
    rng = np.random.default_rng(0)
    for scan in real_world.scans:
        n = len(real_world.viewpoints(scan))
        for start, goal in rng.integers(0, n, size=(5, 2)):
            check_shortest_path(real_world, scan, int(start), int(goal))


def test_isolated_viewpoints_are_infinitely_far_and_stay_put(real_world):
    found = []
    for scan in real_world.scans:
        d = real_world.distances(scan)
        for i in np.flatnonzero(np.isinf(d).sum(axis=1) == len(d) - 1):
            found.append((scan, int(i)))
            vp = real_world.viewpoints(scan)[i]
            assert real_world.navigable(scan, vp) == []
            assert real_world.shortest_path(scan, vp, vp) == [vp]
            assert real_world.path_length(scan, [vp, vp]) == 0.0
    assert len(found) == 8


def test_all_pairs_checksum_recomputes_the_stored_distances(real_world):
    total = 0.0
    for scan in real_world.scans:
        d = real_world.distances(scan)
        total += float(d[np.isfinite(d)].sum())
    assert _bench_all_pairs_checksum(real_world) == pytest.approx(total, rel=1e-12)


def test_index_lookup_and_walks(real_world):
    scan = real_world.scans[0]
    ids = real_world.viewpoints(scan)
    assert [real_world.index_of(scan, v) for v in ids] == list(range(len(ids)))
    np.testing.assert_array_equal(real_world.indices_of(scan, ids[::-1]), np.arange(len(ids))[::-1])
    a, b = real_world.edges(scan)[0]
    positions = real_world.positions(scan)
    length = float(np.linalg.norm(positions[a] - positions[b]))
    walk = [ids[a], ids[a], ids[b], ids[a]]
    assert real_world.is_walk(scan, walk)
    assert real_world.path_length(scan, walk) == pytest.approx(2 * length)
    far = int(
        np.argmax(
            np.where(np.isfinite(real_world.distances(scan)[a]), real_world.distances(scan)[a], -1)
        )
    )
    assert not real_world.is_walk(scan, [ids[a], ids[far]])
    assert not real_world.is_walk(scan, [])
