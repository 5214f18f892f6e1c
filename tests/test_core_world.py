"""The `World` as a read-only value: scans in sorted order whatever order they were asked for,
no returned list or array that aliases the graphs (whose distance matrices are computed once
at load), no settable attribute, and no benchmark helper in the public API."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import altr_core
from altr_core import _native


def corridor(directory: Path, scan: str, n: int) -> None:
    """A straight corridor of `n` viewpoints 1 m apart (`<scan>-0` ... `<scan>-{n-1}`)."""
    records = [
        {
            "image_id": f"{scan}-{i}",
            "pose": [1, 0, 0, float(i), 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
            "included": True,
            "visible": [True] * n,
            "unobstructed": [abs(i - j) == 1 for j in range(n)],
            "height": 1.5,
        }
        for i in range(n)
    ]
    (directory / f"{scan}_connectivity.json").write_text(json.dumps(records))


@pytest.fixture
def world(tmp_path) -> altr_core.World:
    for scan, n in (("b", 3), ("a", 2), ("c", 4)):
        corridor(tmp_path, scan, n)
    return altr_core.load_world(tmp_path)


def test_scans_come_back_sorted_whatever_order_is_asked(tmp_path):
    for scan, n in (("b", 3), ("a", 2), ("c", 4)):
        corridor(tmp_path, scan, n)
    for asked in (["c", "a", "b"], ["b", "c", "a"], ["c", "b"]):
        world = altr_core.load_world(tmp_path, asked)
        assert world.scans == sorted(asked)
        for scan in asked:  # each name still holds its own graph
            n = {"a": 2, "b": 3, "c": 4}[scan]
            assert world.viewpoints(scan) == [f"{scan}-{i}" for i in range(n)]
            assert world.distances(scan)[0, n - 1] == n - 1
    assert altr_core.load_world(tmp_path).scans == ["a", "b", "c"]
    with pytest.raises(ValueError, match="scan 'a' given twice"):
        altr_core.load_world(tmp_path, ["a", "c", "a"])


def test_returned_lists_and_arrays_are_copies(world):
    scan = "c"
    before = {
        "distances": world.distances(scan).copy(),
        "positions": world.positions(scan).copy(),
        "edges": world.edges(scan).copy(),
    }
    world.scans.append("z")
    world.scans.clear()
    world.viewpoints(scan).reverse()
    world.indices_of(scan, ["c-0", "c-1"])[:] = 3
    world.distances(scan)[:] = 0.0
    world.positions(scan)[:] = 7.0
    world.edges(scan)[:] = 0
    world.shortest_path(scan, "c-0", "c-3").clear()
    world.navigable(scan, "c-0").clear()
    assert world.scans == ["a", "b", "c"]
    assert world.viewpoints(scan) == ["c-0", "c-1", "c-2", "c-3"]
    assert world.indices_of(scan, ["c-0", "c-1"]).tolist() == [0, 1]
    for name, array in before.items():
        np.testing.assert_array_equal(getattr(world, name)(scan), array)
    assert world.shortest_path(scan, "c-0", "c-3") == ["c-0", "c-1", "c-2", "c-3"]
    assert world.path_length(scan, ["c-0", "c-1", "c-2"]) == 2.0
    # what the graph answers still agrees with the distance matrix
    assert _native._bench_all_pairs_checksum(world) == pytest.approx(
        sum(float(world.distances(s)[np.isfinite(world.distances(s))].sum()) for s in world.scans)
    )


def test_world_and_navigable_attributes_cannot_be_set(world):
    for name, value in (("scans", ["a"]), ("distances", None), ("extra", 1)):
        with pytest.raises(AttributeError):
            setattr(world, name, value)
    step = world.navigable("b", "b-1")[0]
    for name in ("viewpoint", "index", "distance", "heading"):
        with pytest.raises(AttributeError):
            setattr(step, name, 0)
    with pytest.raises(TypeError):
        altr_core.World()  # no constructor: a World only comes from load_world


def test_benchmark_helpers_are_not_public_api(world):
    public = {name for name in dir(altr_core) if not name.startswith("_")}
    assert public == set(altr_core.__all__)
    assert set(_native.__all__) == set(altr_core.__all__)
    assert not any("checksum" in name for name in dir(altr_core.World))
    assert "_bench_all_pairs_checksum" not in _native.__all__
    # altr.bench still reaches it
    from altr.bench import core

    assert core._bench_all_pairs_checksum is _native._bench_all_pairs_checksum
