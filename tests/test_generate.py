"""The embedded world generator: determinism, file formats, graphs, paths and splits."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import altr_core
from altr.data.generate import SIZES, build_houses, generate_world, get_size

HEX32 = re.compile(r"^[0-9a-f]{32}$")


@pytest.fixture(scope="module")
def world_dir(tmp_path_factory) -> Path:
    return generate_world(tmp_path_factory.mktemp("gen") / "world", size="smoke", seed=0)


@pytest.fixture(scope="module")
def world(world_dir):
    return altr_core.load_world(world_dir / "connectivity")


def _load(root: Path, name: str) -> list[dict]:
    return json.loads((root / "R2R" / f"R2R_{name}.json").read_text())


def _connectivity(root: Path, scan: str) -> list[dict]:
    return json.loads((root / "connectivity" / f"{scan}_connectivity.json").read_text())


def _graph(root: Path, scan: str):
    """(names, xyz, adjacency) over included viewpoints, read straight from the file."""
    records = [r for r in _connectivity(root, scan)]
    keep = [i for i, r in enumerate(records) if r["included"]]
    names = [records[i]["image_id"] for i in keep]
    xyz = np.array([[records[i]["pose"][k] for k in (3, 7, 11)] for i in keep])
    adjacency = np.array([[records[i]["unobstructed"][j] for j in keep] for i in keep])
    return names, xyz, adjacency


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_same_seed_gives_identical_bytes_and_another_seed_differs(world_dir, tmp_path):
    again = _files(generate_world(tmp_path / "again", size="smoke", seed=0))
    assert again == _files(world_dir)
    other = _files(generate_world(tmp_path / "other", size="smoke", seed=1))
    assert other["R2R/R2R_train.json"] != again["R2R/R2R_train.json"]
    assert other["connectivity/scans.txt"] != again["connectivity/scans.txt"]


def test_layout_matches_the_real_data_directory(world_dir):
    for rel in ("connectivity/scans.txt", "R2R/R2R_train.json", "R2R/R2R_val_seen.json",
                "R2R/R2R_val_unseen.json", "R2R/R2R_test.json", "R2R/train_vocab.txt",
                "R2R/trainval_vocab.txt", "R2R/R2R_aug.json", "regions/house_panos_gt.json",
                "regions/region_label.txt", "glove/train_glove.npy", "glove/train_vocab.txt"):
        assert (world_dir / rel).is_file(), rel
    scans = (world_dir / "connectivity" / "scans.txt").read_text().splitlines()
    assert scans == sorted(scans)
    assert sorted(p.name for p in (world_dir / "connectivity").glob("*_connectivity.json")) == [
        f"{s}_connectivity.json" for s in scans
    ]


def test_formats_are_byte_compatible_with_real_files(world_dir, real_data_dir):
    real_labels = (real_data_dir / "regions" / "region_label.txt").read_bytes()
    assert (world_dir / "regions" / "region_label.txt").read_bytes() == real_labels
    # Same serialisation style, checked on the first bytes of each kind of file.
    for rel in ("R2R/R2R_train.json", "R2R/R2R_test.json", "regions/house_panos_gt.json"):
        ours, real = (world_dir / rel).read_text(), (real_data_dir / rel).read_text()
        assert ours[:5] == real[:5], rel
        assert ours.endswith(real[-6:]), rel
        assert ("\", \n" in ours) == ("\", \n" in real), rel
    real_conn = next((real_data_dir / "connectivity").glob("*_connectivity.json")).read_text()
    ours_conn = next((world_dir / "connectivity").glob("*_connectivity.json")).read_text()
    assert ours_conn[:14] == real_conn[:14] == '[{"image_id":"'
    assert (" " in ours_conn) == (" " in real_conn)
    real_bbox = next((real_data_dir / "REVERIE" / "BBox").glob("*.json")).read_text()
    ours_bbox = next((world_dir / "REVERIE" / "BBox").glob("*.json")).read_text()
    assert ours_bbox[:5] == real_bbox[:5] and not ours_bbox.endswith("\n")
    real_keys = list(json.loads((real_data_dir / "R2R" / "R2R_train.json").read_text())[0])
    assert list(_load(world_dir, "train")[0]) == real_keys
    real_test_keys = list(json.loads((real_data_dir / "R2R" / "R2R_test.json").read_text())[0])
    assert list(_load(world_dir, "test")[0]) == real_test_keys


def test_connectivity_records_are_well_formed(world_dir):
    for scan in (world_dir / "connectivity" / "scans.txt").read_text().split():
        records = _connectivity(world_dir, scan)
        n = len(records)
        unob = np.array([r["unobstructed"] for r in records])
        vis = np.array([r["visible"] for r in records])
        for r in records:
            assert list(r) == ["image_id", "pose", "included", "visible", "unobstructed", "height"]
            assert HEX32.match(r["image_id"])
            assert len(r["pose"]) == 16 and r["pose"][12:] == [0, 0, 0, 1]
            rot = np.array(r["pose"]).reshape(4, 4)[:3, :3]
            assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-4)
            assert len(r["visible"]) == len(r["unobstructed"]) == n
            assert 1.3 < r["height"] < 1.7
        assert len({r["image_id"] for r in records}) == n
        assert (unob == unob.T).all() and not unob.diagonal().any()
        assert not (unob & ~vis).any(), "an unobstructed neighbour must be visible"
        excluded = ~np.array([r["included"] for r in records])
        assert not unob[excluded].any()


def test_every_house_is_connected_multi_storey_with_stairs(world_dir, world):
    degrees = []
    for scan in world.scans:
        dist = world.distances(scan)
        assert np.isfinite(dist).all(), f"{scan} graph is not connected"
        names, xyz, adj = _graph(world_dir, scan)
        assert names == world.viewpoints(scan)
        degrees.extend(adj.sum(axis=1).tolist())
        i, j = np.nonzero(np.triu(adj))
        lengths = np.linalg.norm(xyz[i] - xyz[j], axis=1)
        assert lengths.min() > 0.3 and lengths.max() < 3.6
        rise = np.abs(xyz[i, 2] - xyz[j, 2])
        assert (rise > 0.5).any(), f"{scan} has no stair edges"
        assert np.ptp(xyz[:, 2]) > 2.5, f"{scan} has one storey"
    assert 3.3 < np.mean(degrees) < 4.8  # R2R: 4.06


def _check_shortest_walk(root, world, record):
    scan, path = record["scan"], record["path"]
    names, xyz, adj = _graph(root, scan)
    index = {v: i for i, v in enumerate(names)}
    steps = list(zip(path, path[1:], strict=False))
    assert all(adj[index[a], index[b]] for a, b in steps), f"path {record['path_id']} is not a walk"
    if hasattr(world, "is_walk"):
        assert world.is_walk(scan, path)
    length = sum(float(np.linalg.norm(xyz[index[a]] - xyz[index[b]])) for a, b in steps)
    dist = world.distances(scan)
    assert 4 <= len(path) - 1 <= 6
    assert length >= 5.0
    assert length == pytest.approx(dist[index[path[0]], index[path[-1]]], abs=1e-6)
    assert record["distance"] == round(length, 2)


@pytest.mark.parametrize("split", ["train", "val_seen", "val_unseen", "aug"])
def test_paths_are_shortest_walks_of_four_to_six_edges(world_dir, world, split):
    for record in _load(world_dir, split):
        _check_shortest_walk(world_dir, world, record)


def test_splits_are_disjoint_where_r2r_says_so(world_dir):
    splits = {name: _load(world_dir, name) for name in ("train", "val_seen", "val_unseen", "test", "aug")}
    scans = {name: {r["scan"] for r in records} for name, records in splits.items()}
    assert scans["val_seen"] <= scans["train"] and scans["aug"] <= scans["train"]
    assert not scans["val_unseen"] & scans["train"] and not scans["test"] & scans["train"]
    assert not scans["val_unseen"] & scans["test"]
    size = get_size("smoke")
    assert [len(splits[n]) for n in ("train", "val_seen", "val_unseen", "test", "aug")] == [
        size.train_paths, size.val_seen_paths, size.val_unseen_paths, size.test_paths, size.aug_paths]
    ids = [r["path_id"] for name in splits for r in splits[name]]
    assert len(ids) == len(set(ids))
    pairs = [(r["scan"], r["path"][0], r["path"][-1]) for n in ("train", "val_seen", "aug") for r in splits[n]]
    assert len(pairs) == len(set(pairs)), "val_seen / aug must be new paths"
    for record in splits["test"]:
        assert len(record["path"]) == 1 and "distance" not in record
    for name in ("train", "val_seen", "val_unseen", "test"):
        assert all(len(r["instructions"]) == 3 for r in splits[name])
        assert all(0 <= r["heading"] < 2 * np.pi for r in splits[name])


def test_size_registry_and_bad_arguments(tmp_path):
    assert {"smoke", "default", "large"} <= set(SIZES)
    assert SIZES["large"].train_paths == 4675 and SIZES["large"].train_houses == 61
    with pytest.raises(ValueError, match="huge"):
        generate_world(tmp_path / "x", size="huge")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError, match="full"):
        generate_world(tmp_path / "full", size="smoke")
    assert (tmp_path / "full" / "keep.txt").read_text() == "x"


def test_in_memory_houses_match_written_files(world_dir):
    houses = build_houses(get_size("smoke"), 0)
    scans = sorted(h.scan for h in houses.houses)
    assert scans == (world_dir / "connectivity" / "scans.txt").read_text().split()
    for house in houses.houses:
        names = [r["image_id"] for r in _connectivity(world_dir, house.scan)]
        assert names == [vp.image_id for vp in house.viewpoints]


@pytest.mark.slow
def test_default_world_has_r2r_like_statistics(tmp_path):
    # (how long generation takes is a benchmark's business, not a unit test's)
    from altr.data.generate.stats import summary

    root = generate_world(tmp_path / "default", size="default", seed=0)
    stats = summary(root)
    assert stats["graph"]["houses"] == 28
    assert 3.3 < stats["graph"]["degree"] < 4.8
    assert 80 < stats["graph"]["nodes/house"] < 200
    assert 25 <= stats["train"]["tokens"] <= 32
    assert 600 <= stats["vocab"]["train vocab"] <= 1100  # R2R train: 991
    assert stats["train"]["paths"] == 1500 and stats["val_seen"]["scans"] <= stats["train"]["scans"]
