"""Navigable directions against an independent numpy computation of the REFERENCE.md rules,
and the batched teacher against geodesic distances."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_graph import parse_connectivity, write_scan

import altr_core

STEP = math.pi / 6


def round_half_away(x: np.ndarray) -> np.ndarray:
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def numpy_directions(positions: np.ndarray, edges: list[tuple[int, int]]) -> dict:
    """(from, to) -> (heading in [0, 2 pi), elevation, distance, view index), vectorised."""
    pairs = np.array(edges + [(b, a) for a, b in edges], dtype=np.int64).reshape(-1, 2)
    delta = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    heading = np.mod(np.arctan2(delta[:, 0], delta[:, 1]), 2 * np.pi)
    heading = np.where(heading >= 2 * np.pi, 0.0, heading)
    elevation = np.arctan2(delta[:, 2], np.hypot(delta[:, 0], delta[:, 1]))
    level = np.clip(round_half_away(elevation / STEP) + 1, 0, 2)
    k = np.mod(round_half_away(heading / STEP), 12)
    view = (12 * level + k).astype(np.int64)
    distance = np.linalg.norm(delta, axis=1)
    return {
        (int(a), int(b)): (heading[i], elevation[i], distance[i], int(view[i]))
        for i, (a, b) in enumerate(pairs)
    }


def check_navigable(world: altr_core.World, scan: str, path: Path) -> None:
    ids, positions, edges = parse_connectivity(path)
    want = numpy_directions(positions, edges)
    neighbours = {i: [] for i in range(len(ids))}
    for a, b in want:
        neighbours[a].append(b)
    for i, vp in enumerate(ids):
        got = world.navigable(scan, vp)
        assert [d.index for d in got] == sorted(neighbours[i])
        for d in got:
            heading, elevation, distance, view = want[i, d.index]
            assert d.viewpoint == ids[d.index]
            assert d.heading == pytest.approx(heading, abs=1e-12)
            assert 0.0 <= d.heading < 2 * math.pi
            assert d.elevation == pytest.approx(elevation, abs=1e-12)
            assert d.distance == pytest.approx(distance, rel=1e-12)
            assert d.view_index == view, (scan, vp, d)


def test_real_navigable_directions_match_numpy(real_data_dir, real_world):
    for scan in real_world.scans:
        check_navigable(
            real_world, scan, real_data_dir / "connectivity" / f"{scan}_connectivity.json"
        )


def one_edge_world(tmp: Path, delta: tuple[float, float, float]) -> altr_core.World:
    records = []
    for i, (x, y, z) in enumerate([(0.0, 0.0, 0.0), delta]):
        records.append(
            {
                "image_id": f"v{i}",
                "pose": [1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, z, 0, 0, 0, 1],
                "included": True,
                "visible": [True, True],
                "unobstructed": [i == 1, i == 0],
                "height": 1.5,
            }
        )
    write_scan(tmp, "one", records)
    return altr_core.load_world(tmp)


@settings(max_examples=200, deadline=None)
@given(
    heading_deg=st.floats(0, 360, exclude_max=True),
    elevation_deg=st.floats(-80, 80),
    distance=st.floats(0.5, 20),
)
def test_view_index_follows_the_reference_rule(heading_deg, elevation_deg, distance):
    h, e = math.radians(heading_deg), math.radians(elevation_deg)
    delta = (
        distance * math.cos(e) * math.sin(h),
        distance * math.cos(e) * math.cos(h),
        distance * math.sin(e),
    )
    with tempfile.TemporaryDirectory() as tmp:
        (d,) = one_edge_world(Path(tmp), delta).navigable("one", "v0")
    # away from the rounding boundaries the view is the nearest one
    if abs((heading_deg / 30) % 1 - 0.5) > 1e-6 and abs((elevation_deg / 30) % 1 - 0.5) > 1e-6:
        level = min(2, max(0, round(elevation_deg / 30) + 1))
        assert d.view_index == 12 * level + round(heading_deg / 30) % 12
    assert d.heading == pytest.approx(h, abs=1e-9) or d.heading == pytest.approx(
        h - 2 * math.pi, abs=1e-9
    )
    assert d.elevation == pytest.approx(e, abs=1e-9)
    assert d.distance == pytest.approx(distance, rel=1e-9)


def test_directions_along_the_axes(tmp_path):
    # +y is heading 0, +x heading 90 deg (clockwise), straight up clips to the top row
    cases = {
        (0, 1, 0): (0.0, 12),
        (1, 0, 0): (math.pi / 2, 15),
        (0, -1, 0): (math.pi, 18),
        (-1, 0, 0): (3 * math.pi / 2, 21),
        (0, 1, 5): (0.0, 24),
        (0, 1, -5): (0.0, 0),
    }
    for i, (delta, (heading, view)) in enumerate(cases.items()):
        sub = tmp_path / str(i)
        sub.mkdir()
        (d,) = one_edge_world(sub, tuple(map(float, delta))).navigable("one", "v0")
        assert d.heading == pytest.approx(heading)
        assert d.view_index == view


def test_teacher_follows_shortest_paths(real_world):
    rng = np.random.default_rng(1)
    scans, starts, goals = [], [], []
    for scan in real_world.scans[:30]:
        ids, d = real_world.viewpoints(scan), real_world.distances(scan)
        for a, b in rng.integers(0, len(ids), size=(4, 2)):
            if np.isfinite(d[a, b]):
                scans.append(scan)
                starts.append(ids[a])
                goals.append(ids[b])
    here, travelled = list(starts), [0.0] * len(starts)
    for _ in range(200):
        actions = real_world.teacher_actions(scans, here, goals)
        hops = real_world.next_hops(scans, here, goals)
        assert actions.dtype == np.int64 and actions.shape == (len(scans),)
        if (actions == -1).all():
            break
        for i, action in enumerate(actions):
            if action == -1:
                assert here[i] == goals[i] and hops[i] == here[i]
                continue
            step = real_world.navigable(scans[i], here[i])[action]
            assert step.viewpoint == hops[i]
            travelled[i] += step.distance
            here[i] = hops[i]
    assert here == goals
    for i, scan in enumerate(scans):
        d = real_world.distances(scan)
        a, b = real_world.index_of(scan, starts[i]), real_world.index_of(scan, goals[i])
        assert travelled[i] == pytest.approx(d[a, b], rel=1e-9, abs=1e-9)


def test_teacher_rejects_unreachable_goals_and_ragged_batches(real_world):
    for scan in real_world.scans:
        d = real_world.distances(scan)
        lonely = np.flatnonzero(np.isinf(d).sum(axis=1) == len(d) - 1)
        if len(lonely):
            ids = real_world.viewpoints(scan)
            other = ids[(int(lonely[0]) + 1) % len(ids)]
            with pytest.raises(ValueError, match=f"scan '{scan}'.*not reachable"):
                real_world.teacher_actions([scan], [other], [ids[lonely[0]]])
            break
    scan = real_world.scans[0]
    vp = real_world.viewpoints(scan)[0]
    with pytest.raises(ValueError, match="same length"):
        real_world.teacher_actions([scan, scan], [vp], [vp, vp])
    assert real_world.teacher_actions([], [], []).shape == (0,)


def test_navigable_repr_names_the_neighbour(real_world):
    scan = real_world.scans[0]
    d = real_world.navigable(scan, real_world.viewpoints(scan)[0])[0]
    assert d.viewpoint in repr(d) and "view_index" in repr(d)
    assert json.dumps([d.heading, d.elevation, d.distance, d.view_index, d.index])
