"""Line-of-sight features (altr.data.features.sight): geometry of the direction split, the
blocks of one viewpoint on a hand-made scan, independence from the R2R files, and the real
data's doorway property."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from altr.data.features.sight import (
    N_STATS,
    ScanGeometry,
    SightFeatureConfig,
    build_sight_features,
    direction_weights,
    read_scan_geometry,
    sight_block,
)

E = 3


def test_a_direction_between_two_view_columns_is_split_linearly():
    source = np.zeros(3)
    targets = np.array([[0.0, 2.0, 0.0],  # straight ahead of +y, on the horizon: view 12 only
                        [1.0, 1.0, 0.0],  # 45 degrees clockwise: half view 13, half view 14
                        [0.0, 2.0, -2.0],  # 45 degrees down: the lower row
                        [-1.0, 0.0, 0.0]])  # 270 degrees: view 21 (column 9)
    views, split = direction_weights(source, targets)
    assert views[0, 0] == 12 and split[0, 0] == pytest.approx(1.0)
    assert set(views[1]) == {13, 14} and split[1] == pytest.approx([0.5, 0.5])
    assert views[2, 0] == 0 and split[2, 0] == pytest.approx(1.0)
    assert views[3, 0] == 21 and split[3, 0] == pytest.approx(1.0)
    np.testing.assert_allclose(split.sum(1), 1.0)


def _scan() -> ScanGeometry:
    # i = 0 at the origin sees j = 1 (2 m ahead, +y, other room) and j = 2 (6 m ahead, third
    # room); j = 3 is visible but not included; j = 4 is included but not visible.
    positions = np.array([[0, 0, 0], [0, 2, 0], [0, 6, 0], [2, 0, 0], [-2, 0, 0]], dtype=float)
    visible = np.zeros((5, 5), dtype=bool)
    visible[0, [1, 2, 3]] = True
    included = np.array([True, True, True, False, True])
    return ScanGeometry([f"v{k}" for k in range(5)], positions, included, visible)


def test_a_view_says_which_rooms_and_objects_lie_in_its_direction():
    geometry = _scan()
    here, kitchen, hall = np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])
    rooms = [here, kitchen, hall, np.array([9.0, 9, 9]), np.array([7.0, 7, 7])]
    objects = [None, np.array([0, 2.0, 0]), np.array([0, 0, 4.0]), np.array([5.0, 5, 5]), np.array([6.0, 6, 6])]
    own = np.zeros((36, 2 * E + 2))
    own[12, :E] = [0.5, 0.5, 0.5]  # an object annotated in view 12 at i
    own[:, E : 2 * E] = here
    own[12, 2 * E :] = [math.log1p(1), 0.3]
    block = sight_block(0, geometry, own, rooms, objects, E)
    assert block.shape == (36, 4 * E + N_STATS)
    w1, w2 = math.exp(-2 / 3), math.exp(-6 / 3)
    expected_room = (w1 * kitchen + w2 * hall) / (w1 + w2)
    np.testing.assert_allclose(block[12, E : 2 * E], expected_room)  # the nearest room dominates
    np.testing.assert_allclose(block[12, 2 * E : 3 * E], (w1 * objects[1] + w2 * objects[2]) / (w1 + w2))
    np.testing.assert_allclose(block[12, :E], own[12, :E])
    np.testing.assert_allclose(block[:, 3 * E : 4 * E], np.broadcast_to(here, (36, E)))  # where it stands
    np.testing.assert_allclose(block[12, 4 * E :], [math.log1p(1), 0.3, math.log1p(2.0), 2.0])
    # the view towards the excluded (3) and the invisible (4) viewpoint sees nothing
    for view in (15, 21):
        assert not block[view, E : 3 * E].any() and block[view, 4 * E + 3] == 0.0


def test_a_viewpoint_that_sees_nothing_keeps_only_its_own_rows():
    geometry = _scan()
    own = np.random.default_rng(0).normal(size=(36, 2 * E + 2))
    block = sight_block(4, geometry, own, [None] * 5, [None] * 5, E)
    np.testing.assert_allclose(block[:, :E], own[:, :E])
    assert not block[:, E : 3 * E].any() and not block[:, 4 * E + 2 :].any()


def test_a_connectivity_record_without_visibility_is_refused_by_name(tmp_path):
    path = tmp_path / "x_connectivity.json"
    path.write_text(json.dumps([{"image_id": "a", "pose": [0] * 16, "included": True}]))
    with pytest.raises(ValueError, match="x_connectivity.json.*visible"):
        read_scan_geometry(path)
    path.write_text("[{")
    with pytest.raises(ValueError, match="x_connectivity.json"):
        read_scan_geometry(path)


def test_features_do_not_depend_on_the_r2r_files(smoke_data_dir, tmp_path):
    from altr.data import DataDir

    changed = tmp_path / "world"
    shutil.copytree(smoke_data_dir, changed)
    for split in (changed / "R2R").glob("R2R_*.json"):
        items = json.loads(split.read_text())
        split.write_text(json.dumps(items[: max(1, len(items) // 3)]))  # other paths, other vocabulary
    config = SightFeatureConfig(components=8)
    first = build_sight_features(DataDir(smoke_data_dir), config, tmp_path / "a")
    second = build_sight_features(DataDir(changed), config, tmp_path / "b")
    assert first.dim == 4 * 8 + N_STATS and len(first) == len(second)
    for key in list(first.keys())[:50]:
        np.testing.assert_array_equal(first.get(*key), second.get(*key))


def test_real_views_towards_another_room_name_that_room(real_data_dir):
    """On the real data: from a viewpoint, the view in the direction of a near neighbour in
    another room holds a room-ahead vector closer to that room than to the room here."""
    from altr.data import DataDir
    from altr.data.features.objects import read_room_index

    data = DataDir(real_data_dir)
    store = data.features("sight")
    e = (store.dim - N_STATS) // 4
    rooms = read_room_index(real_data_dir / "regions", 31)
    hits = total = 0
    for scan in sorted(data.world.scans)[:6]:
        geometry = read_scan_geometry(data.connectivity_dir / f"{scan}_connectivity.json")
        labels = rooms.get(scan, {})
        for i, vp in enumerate(geometry.ids):
            if not geometry.included[i]:
                continue
            row = store.get(scan, vp)
            for j in np.flatnonzero(geometry.visible[i] & geometry.included):
                near = np.linalg.norm(geometry.positions[j] - geometry.positions[i]) < 3.5
                if j == i or not near or labels.get(vp) in (None, labels.get(geometry.ids[j])):
                    continue
                views, split = direction_weights(geometry.positions[i], geometry.positions[j][None])
                ahead = row[views[0][split[0].argmax()], e : 2 * e]
                other = store.get(scan, geometry.ids[j])[0, 3 * e : 4 * e]
                here = row[0, 3 * e : 4 * e]
                cos = [float(ahead @ r / (np.linalg.norm(ahead) * np.linalg.norm(r) + 1e-9)) for r in (other, here)]
                hits, total = hits + (cos[0] > cos[1]), total + 1
    assert total > 100 and hits / total > 0.8  # measured: 0.89 over the first 30 scans


@pytest.mark.parametrize("source", ["sight", "grounded"])
def test_object_names_read_the_train_vocabulary_only(source, smoke_data_dir, tmp_path, monkeypatch):
    """Every word of R2R's val and test text and every row of the trainval vectors changed:
    the view features stay the same, byte for byte (a name word must not get its vector
    because val text contains it). Changing the train vectors does change them."""
    from altr.data import DataDir

    def build(world, name):
        monkeypatch.setenv("ALTR_CACHE", str(tmp_path / f"cache-{name}"))
        store = DataDir(world).features(source)
        return {key: store.get(*key) for key in store.keys()}

    changed = tmp_path / "val-changed"
    shutil.copytree(smoke_data_dir, changed)
    for split in (changed / "R2R").glob("R2R_*.json"):
        if "train" not in split.name:
            items = json.loads(split.read_text())
            for item in items:
                item["instructions"] = ["walk past the barbecue and the mantle by the outlet"] * len(item["instructions"])
            split.write_text(json.dumps(items))
    rng = np.random.default_rng(0)
    vocab_path = changed / "glove" / "trainval_vocab.txt"
    vocab_path.write_text(vocab_path.read_text() + "barbecue\nmantle\noutlet\n")
    rows = len(vocab_path.read_text().splitlines())
    np.save(changed / "glove" / "trainval_glove.npy", rng.normal(size=(rows, 300)).astype(np.float32))
    (changed / "R2R" / "trainval_vocab.txt").write_text(vocab_path.read_text())

    original, val_changed = build(smoke_data_dir, "original"), build(changed, "val-changed")
    assert original.keys() == val_changed.keys()
    for key, rows_of_views in original.items():
        np.testing.assert_array_equal(rows_of_views, val_changed[key])

    train_changed = tmp_path / "train-changed"
    shutil.copytree(smoke_data_dir, train_changed)
    train = np.load(train_changed / "glove" / "train_glove.npy")
    np.save(train_changed / "glove" / "train_glove.npy", rng.normal(size=train.shape).astype(np.float32))
    moved = build(train_changed, "train-changed")
    assert any(not np.array_equal(original[key], moved[key]) for key in original)
