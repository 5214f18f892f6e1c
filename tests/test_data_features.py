"""Feature stores: view order, the object-semantic source (real data and a tiny fixture),
memory-mapped caches, and the errors of each bad input."""

from __future__ import annotations

import json
import math
import shutil
from collections import Counter

import numpy as np
import pytest

from altr.data import DataDir, view_orientations
from altr.data.features import (
    FEATURE_SOURCES,
    MemmapFeatureStore,
    ObjectFeatureConfig,
    open_features,
)
from altr.data.features.objects import OTHER, build_object_features

SCAN, OTHER_SCAN = "TinyTrain01", "TinyUnseen1"
VPS = {SCAN: ["a0", "a1", "a2"], OTHER_SCAN: ["b0", "b1"]}


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ALTR_CACHE", str(tmp_path / "cache"))


def test_view_orientations_follow_reference_order():
    o = view_orientations()
    assert o.shape == (36, 4) and o.dtype == np.float32
    c30 = math.cos(math.radians(30))
    np.testing.assert_allclose(o[0], [0, 1, -0.5, c30], atol=1e-6)  # heading 0, looking down
    np.testing.assert_allclose(o[15], [1, 0, 0, 1], atol=1e-6)  # heading 90 (towards +x), horizon
    np.testing.assert_allclose(o[26], [c30, 0.5, 0.5, c30], atol=1e-6)  # heading 60, looking up
    np.testing.assert_allclose(o[:, 0] ** 2 + o[:, 1] ** 2, 1, atol=1e-6)


# ---------------------------------------------------------------- a tiny world in the R2R layout
def _node(image_id, x, neighbours, n):
    pose = [1, 0, 0, x, 0, 1, 0, 0, 0, 0, 1, 1.5, 0, 0, 0, 1]
    return {
        "image_id": image_id,
        "pose": pose,
        "included": True,
        "visible": [j in neighbours for j in range(n)],
        "unobstructed": [j in neighbours for j in range(n)],
        "height": 1.5,
    }


def _bbox(viewpoint, objects):
    return {viewpoint: {str(i): obj for i, obj in enumerate(objects)}}


def make_tiny_world(root):
    """Two scans (3 and 2 viewpoints in a line); a1 has no BBox file, b1 no room label."""
    (root / "connectivity").mkdir(parents=True)
    for scan, vps in VPS.items():
        nodes = [_node(vp, 2.0 * i, {i - 1, i + 1}, len(vps)) for i, vp in enumerate(vps)]
        (root / "connectivity" / f"{scan}_connectivity.json").write_text(json.dumps(nodes))
    (root / "R2R").mkdir()
    record = {
        "distance": 4.0,
        "scan": SCAN,
        "path_id": 1,
        "path": VPS[SCAN],
        "heading": 0.0,
        "instructions": ["walk ahead"],
    }
    (root / "R2R" / "R2R_train.json").write_text(json.dumps([record]))
    unseen = dict(record, scan=OTHER_SCAN, path_id=2, path=VPS[OTHER_SCAN])
    (root / "R2R" / "R2R_val_unseen.json").write_text(json.dumps([unseen]))
    (root / "regions").mkdir()
    (root / "regions" / "region_label.txt").write_text("a,bathroom\nb,bedroom\nh,hallway")
    (root / "regions" / "house_panos_gt.json").write_text(
        json.dumps({SCAN: {"a0": 0, "a1": 2, "a2": 1}, OTHER_SCAN: {"b0": 1}})
    )
    bbox = root / "REVERIE" / "BBox"
    bbox.mkdir(parents=True)
    files = {
        f"{SCAN}_a0": _bbox(
            "a0", [{"name": "Bath#Cabinet", "visible_pos": [14], "bbox2d": [[0, 0, 320, 240]]}]
        ),
        f"{SCAN}_a2": _bbox(
            "a2",
            [
                {
                    "name": "chair",
                    "visible_pos": [3, 4],
                    "bbox2d": [[0, 0, 64, 48], [10, 10, 640, 480]],
                },
                {"name": "chair", "visible_pos": [4], "bbox2d": [[0, 0, 64, 48]]},
                {"name": "bath cabinet", "visible_pos": [], "bbox2d": []},
            ],
        ),
        f"{OTHER_SCAN}_b0": _bbox(
            "b0", [{"name": "piano", "visible_pos": [20], "bbox2d": [[0, 0, 640, 480]]}]
        ),
        f"{OTHER_SCAN}_b1": _bbox("b1", []),
    }
    for name, content in files.items():
        (bbox / f"{name}.json").write_text(json.dumps(content))
    return root


@pytest.fixture
def tiny(tmp_path):
    return DataDir(make_tiny_world(tmp_path / "tiny"))


def test_object_annotated_only_in_view_14_shows_up_in_view_14_only(tiny):
    store = tiny.features("objects", min_count=1, workers=1)
    categories = json.loads((store.folder / "categories.json").read_text())["categories"]
    assert categories == ["bath cabinet", "chair", OTHER]  # '#' joins words; train scans only
    a0 = store.get(SCAN, "a0")
    column = categories.index("bath cabinet")
    assert np.flatnonzero(a0[:, column]).tolist() == [14]
    assert a0[14, column] == pytest.approx(math.sqrt(0.25))  # 320x240 of 640x480, sqrt-compressed


def test_object_areas_sum_per_category_and_view(tiny):
    store = tiny.features("objects", min_count=1, workers=1)
    a2 = store.get(SCAN, "a2")
    small = 64 * 48 / (640 * 480)
    assert a2[3, 1] == pytest.approx(math.sqrt(small))
    assert a2[4, 1] == pytest.approx(math.sqrt(1 + small))
    assert np.count_nonzero(a2[:, :3]) == 2


def test_room_one_hot_and_other_bucket(tiny):
    store = tiny.features("objects", min_count=1, workers=1)
    assert store.dim == 3 + 3
    b0 = store.get(OTHER_SCAN, "b0")
    assert b0[20, 2] == pytest.approx(1.0)  # "piano" is never seen in training scans -> other
    np.testing.assert_array_equal(b0[:, 3:], np.tile([0, 1, 0], (36, 1)))  # bedroom in all views


def test_fallbacks_are_counted_not_silent(tiny):
    store = tiny.features("objects", min_count=1, workers=1)
    assert store.meta["fallbacks"] == {"no_bbox_file": 1, "no_room_label": 1}
    a1 = store.get(SCAN, "a1")  # no BBox file: zero object part, room one-hot kept
    assert not a1[:, :3].any() and (a1[:, 3 + 2] == 1).all()
    b1 = store.get(OTHER_SCAN, "b1")  # annotated (nothing within 3 m) but no room label
    assert not b1.any()


def test_category_vocabulary_uses_training_scans_only(tiny):
    store = tiny.features("objects", min_count=2, workers=1)  # chair: 1 viewpoint; others too
    categories = json.loads((store.folder / "categories.json").read_text())["categories"]
    assert categories == [OTHER]
    assert store.get(SCAN, "a0")[14, 0] == pytest.approx(0.5)


def test_object_features_do_not_depend_on_worker_count(tiny, tmp_path):
    one = build_object_features(tiny, ObjectFeatureConfig(min_count=1), tmp_path / "w1", workers=1)
    two = build_object_features(tiny, ObjectFeatureConfig(min_count=1), tmp_path / "w2", workers=2)
    np.testing.assert_array_equal(np.asarray(one.array), np.asarray(two.array))
    assert list(one.keys()) == list(two.keys())


def test_unknown_viewpoint_and_scan_raise_keyerror_naming_both(tiny):
    store = tiny.features("objects", min_count=1, workers=1)
    with pytest.raises(KeyError, match=r"scan 'TinyTrain01' viewpoint 'zz'"):
        store.get(SCAN, "zz")
    with pytest.raises(KeyError, match=r"scan 'Nowhere' viewpoint 'a0'"):
        store.get_many("Nowhere", ["a0"])
    assert store.get_many(SCAN, VPS[SCAN]).shape == (3, 36, store.dim)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", r"TinyTrain01_a0\.json: malformed JSON at line 1"),
        (json.dumps(_bbox("a9", [])), r"TinyTrain01_a0\.json: expected one top-level key 'a0'"),
        (
            json.dumps(_bbox("a0", [{"name": "x", "visible_pos": [36], "bbox2d": [[0, 0, 1, 1]]}])),
            r"object 0: visible_pos 36",
        ),
        (
            json.dumps(
                _bbox("a0", [{"name": "x", "visible_pos": [1, 2], "bbox2d": [[0, 0, 1, 1]]}])
            ),
            r"2 visible_pos but 1 bbox2d",
        ),
        (
            json.dumps(_bbox("a0", [{"name": "x", "visible_pos": [1], "bbox2d": [[0, 0, -1, 1]]}])),
            r"w, h >= 0",
        ),
        (
            json.dumps(_bbox("a0", [{"visible_pos": [1], "bbox2d": [[0, 0, 1, 1]]}])),
            r"needs 'name'",
        ),
    ],
)
def test_bad_annotation_names_file_and_object(tiny, content, message):
    (tiny.root / "REVERIE" / "BBox" / f"{SCAN}_a0.json").write_text(content)
    with pytest.raises(ValueError, match=message):
        tiny.features("objects", min_count=1, workers=1)


def test_bad_room_index_names_file(tiny):
    (tiny.root / "regions" / "house_panos_gt.json").write_text(json.dumps({SCAN: {"a0": 3}}))
    with pytest.raises(
        ValueError,
        match=r"house_panos_gt\.json: scan 'TinyTrain01' viewpoint 'a0': room 3 is not in 0\.\.2",
    ):
        tiny.features("objects", min_count=1, workers=1)


def test_registry_names_sources_and_rejects_unknown(tiny):
    assert {"objects", "tsv", "hdf5"} <= set(FEATURE_SOURCES)
    with pytest.raises(KeyError, match="unknown feature source 'resnet'"):
        open_features(tiny, "resnet")


# ---------------------------------------------------------------- the real object features
REAL_CHAIR = ("RPmz2sHmrrY", "eed1d184bb7d4b9eb6b18f0755937e24")  # one chair, only in view 1


@pytest.fixture(scope="module")
def real_objects(real_data_dir, tmp_path_factory):
    """The real object features, built in-process (workers=1) with every annotation file read
    counted: what keeps the build fast is reading each file once (its time is measured by
    altr.bench, not asserted here)."""
    import altr.data.features.objects as objects

    dd = DataDir(real_data_dir)
    folder = tmp_path_factory.mktemp("objects")
    reads: Counter[str] = Counter()
    parse = objects.parse_bbox_file

    def counted(path, viewpoint):
        reads[str(path)] += 1
        return parse(path, viewpoint)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(objects, "parse_bbox_file", counted)
        store = build_object_features(dd, ObjectFeatureConfig(), folder / "store", workers=1)
    yield dd, store, reads
    del store
    shutil.rmtree(folder, ignore_errors=True)  # ~200 MB


def test_real_object_features_cover_every_viewpoint_reading_each_file_once(real_objects, real_data_dir):
    dd, store, reads = real_objects
    assert len(store) == 10567 == sum(len(dd.world.viewpoints(s)) for s in dd.world.scans)
    assert reads and set(reads.values()) == {1}
    assert len(reads) == len(list((real_data_dir / "REVERIE" / "BBox").glob("*.json")))
    assert store.meta["fallbacks"] == {}  # every included viewpoint has a BBox file and a room
    assert isinstance(store.array, np.memmap)
    x = store.get(*REAL_CHAIR)
    assert x.shape == (36, store.dim) and x.dtype == np.float32 and np.isfinite(x).all()


def test_real_object_in_one_view_appears_in_that_view_only(real_objects, real_data_dir):
    _, store, _ = real_objects
    categories = json.loads((store.folder / "categories.json").read_text())["categories"]
    chair = store.get(*REAL_CHAIR)[:, categories.index("chair")]
    assert np.flatnonzero(chair).tolist() == [1]
    assert chair[1] == pytest.approx(math.sqrt(40 * 12 / (640 * 480)), rel=1e-6)


def test_real_room_part_is_the_room_label(real_objects, real_data_dir):
    _, store, _ = real_objects
    rooms = json.loads((real_data_dir / "regions" / "house_panos_gt.json").read_text())
    n_objects = store.meta["n_categories"]
    scan, vp = REAL_CHAIR
    room = store.get(scan, vp)[:, n_objects:]
    assert room.shape == (36, 31)
    assert (room.argmax(axis=1) == rooms[scan][vp]).all() and (room.sum(axis=1) == 1).all()


def test_real_cache_reopens_without_reading_the_array(real_objects):
    _, store, _ = real_objects
    again = MemmapFeatureStore(store.folder)
    # memory-mapped read-only: opening costs no read of the ~200 MB, whatever the machine
    assert isinstance(again.array, np.memmap) and again.array.mode == "r"
    np.testing.assert_array_equal(again.get(*REAL_CHAIR), store.get(*REAL_CHAIR))
