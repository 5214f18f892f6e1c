"""TSV (ResNet-152 baseline format) and HDF5 (HAMT / DUET) feature files: round trips through
the memory-mapped cache, and an error naming the record for every kind of bad input."""

from __future__ import annotations

import base64
import csv

import h5py
import numpy as np
import pytest

from altr.data import DataDir
from altr.data.features import MemmapFeatureStore
from altr.data.features.hdf5 import write_hdf5
from altr.data.features.tsv import write_tsv

D = 16  # small stand-in for 2048; the format does not fix D
KEYS = [("scanAAAAAAA", "v0"), ("scanAAAAAAA", "v1"), ("scanBBBBBBB", "w0")]


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ALTR_CACHE", str(tmp_path / "cache"))


@pytest.fixture
def rows():
    rng = np.random.default_rng(0)
    return {key: rng.normal(size=(36, D)).astype(np.float32) for key in KEYS}


def write_baseline_tsv(path, rows, mangle=None):
    """Written the way the R2R baseline's feature script wrote it: csv.DictWriter, tab
    separated, no header, base64 of the float32 bytes."""
    fields = ["scanId", "viewpointId", "image_w", "image_h", "vfov", "features"]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, delimiter="\t", fieldnames=fields)
        for (scan, vp), x in rows.items():
            item = {
                "scanId": scan,
                "viewpointId": vp,
                "image_w": 640,
                "image_h": 480,
                "vfov": 60,
                "features": base64.b64encode(x.tobytes()).decode(),
            }
            if mangle:
                mangle(item)
            writer.writerow(item)


def test_tsv_round_trip_and_cache(tmp_path, rows):
    path = tmp_path / "ResNet-152-imagenet.tsv"
    write_baseline_tsv(path, rows)
    dd = DataDir(tmp_path)
    store = dd.features("tsv", path)
    assert isinstance(store, MemmapFeatureStore) and isinstance(store.array, np.memmap)
    assert store.dim == D and len(store) == 3
    for key, x in rows.items():
        got = store.get(*key)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, x)
    np.testing.assert_array_equal(
        store.get_many("scanAAAAAAA", ["v1", "v0"]), np.stack([rows[KEYS[1]], rows[KEYS[0]]])
    )
    again = dd.features("tsv", path)  # cached: same folder, no reconversion
    assert again.folder == store.folder
    with pytest.raises(KeyError, match=r"scan 'scanBBBBBBB' viewpoint 'v0'"):
        store.get("scanBBBBBBB", "v0")


def test_tsv_writer_matches_reader(tmp_path, rows):
    path = tmp_path / "mine.tsv"
    write_tsv(path, rows)
    store = DataDir(tmp_path).features("tsv", path)
    np.testing.assert_array_equal(store.get(*KEYS[2]), rows[KEYS[2]])


def test_tsv_large_rows_need_the_raised_field_limit(tmp_path):
    """One real ResNet row is ~400 KB of base64, above csv's default 128 KB field limit."""
    rows = {("scanCCCCCCC", "v0"): np.ones((36, 2048), np.float32)}
    path = tmp_path / "big.tsv"
    write_baseline_tsv(path, rows)
    assert path.stat().st_size > 131072
    store = DataDir(tmp_path).features("tsv", path)
    assert store.dim == 2048 and store.get("scanCCCCCCC", "v0").sum() == 36 * 2048


def _bad_tsv(tmp_path, rows, mangle_row, mangle):
    def apply(item):
        if (item["scanId"], item["viewpointId"]) == KEYS[mangle_row]:
            mangle(item)

    path = tmp_path / "bad.tsv"
    write_baseline_tsv(path, rows, apply)
    return path


def _nan_features(item):
    x = np.zeros((36, D), np.float32)
    x[7, 3] = np.nan
    item["features"] = base64.b64encode(x.tobytes()).decode()


@pytest.mark.parametrize(
    ("mangle", "message"),
    [
        (
            lambda item: item.update(features=item["features"][:-7]),
            r"line 2 \(scan 'scanAAAAAAA' viewpoint 'v1'\): features field is not valid base64 \(truncated record\?\)",
        ),
        (
            lambda item: item.update(features=item["features"][:-16]),
            r"line 2 .*wrong feature shape: \d+ floats, expected \(36, 16\)",
        ),
        (
            lambda item: item.update(
                features=base64.b64encode(np.zeros((36, 8), np.float32).tobytes()).decode()
            ),
            r"line 2 .*wrong feature shape",
        ),
        (_nan_features, r"line 2 .*non-finite feature value \(NaN or inf\) in view 7"),
        (lambda item: item.update(vfov="sixty"), r"line 2 .*field vfov is not a number"),
        (
            lambda item: item.update(viewpointId="v0"),
            r"line 2 .*duplicate record \(first at line 1\)",
        ),
    ],
)
def test_bad_tsv_record_names_line_scan_and_viewpoint(tmp_path, rows, mangle, message):
    path = _bad_tsv(tmp_path, rows, 1, mangle)
    with pytest.raises(ValueError, match=message):
        DataDir(tmp_path).features("tsv", path)
    assert not list((tmp_path / "cache" / "features").iterdir())  # no half-written cache left


def test_truncated_tsv_file_is_an_error(tmp_path, rows):
    path = tmp_path / "cut.tsv"
    write_baseline_tsv(path, rows)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 1001])  # a download cut off in the last record
    with pytest.raises(ValueError, match=r"line 3 \(scan 'scanBBBBBBB' viewpoint 'w0'\)"):
        DataDir(tmp_path).features("tsv", path)
    path.write_text("scanAAAAAAA\tv0\t640\n")
    with pytest.raises(ValueError, match=r"line 1: expected 6 tab-separated fields"):
        DataDir(tmp_path).features("tsv", path)


def test_missing_feature_file_and_missing_path(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nope\.tsv"):
        DataDir(tmp_path).features("tsv", tmp_path / "nope.tsv")
    with pytest.raises(ValueError, match="needs the path"):
        DataDir(tmp_path).features("hdf5")


def test_hdf5_round_trip(tmp_path, rows):
    path = tmp_path / "vit.hdf5"
    with h5py.File(path, "w") as handle:  # the HAMT / DUET layout
        for (scan, vp), x in rows.items():
            handle.create_dataset(f"{scan}_{vp}", data=x)
    store = DataDir(tmp_path).features("hdf5", path)
    assert store.dim == D and len(store) == 3 and isinstance(store.array, np.memmap)
    for key, x in rows.items():
        np.testing.assert_array_equal(store.get(*key), x)
    mine = tmp_path / "mine.h5"
    write_hdf5(mine, rows)
    np.testing.assert_array_equal(
        DataDir(tmp_path).features("hdf5", mine).get(*KEYS[0]), rows[KEYS[0]]
    )


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        (
            "scanBBBBBBB_w0",
            np.zeros((35, D), np.float32),
            r"dataset 'scanBBBBBBB_w0': wrong feature shape \(35, 16\), expected \(36, 16\)",
        ),
        (
            "scanBBBBBBB_w0",
            np.zeros((36, D + 1), np.float32),
            r"wrong feature shape \(36, 17\), expected \(36, 16\)",
        ),
        (
            "scanBBBBBBB_w0",
            np.full((36, D), np.inf, np.float32),
            r"dataset 'scanBBBBBBB_w0': non-finite feature value",
        ),
        (
            "noviewpoint",
            np.zeros((36, D), np.float32),
            r"dataset key 'noviewpoint' is not of the form",
        ),
    ],
)
def test_bad_hdf5_names_dataset(tmp_path, rows, key, value, message):
    path = tmp_path / "bad.h5"
    with h5py.File(path, "w") as handle:
        for (scan, vp), x in list(rows.items())[:2]:
            handle.create_dataset(f"{scan}_{vp}", data=x)
        handle.create_dataset(key, data=value)
    with pytest.raises(ValueError, match=message):
        DataDir(tmp_path).features("hdf5", path)


def test_not_an_hdf5_file(tmp_path):
    path = tmp_path / "fake.h5"
    path.write_text("hello")
    with pytest.raises(ValueError, match=r"fake\.h5: not a readable HDF5 file"):
        DataDir(tmp_path).features("hdf5", path)


def test_tsv_blank_lines_are_skipped(tmp_path, rows):
    path = tmp_path / "gaps.tsv"
    write_baseline_tsv(path, rows)
    lines = path.read_text().splitlines(keepends=True)
    path.write_text(lines[0] + "\n" + "".join(lines[1:]) + "\n\n")  # 3 records on 6 lines
    store = DataDir(tmp_path).features("tsv", path)
    assert len(store) == 3 and store.array.shape == (3, 36, D)
    np.testing.assert_array_equal(store.get(*KEYS[2]), rows[KEYS[2]])


def test_non_utf8_tsv_names_line(tmp_path, rows):
    path = tmp_path / "latin1.tsv"
    write_baseline_tsv(path, rows)
    lines = path.read_bytes().split(b"\n")
    lines[1] = lines[1].replace(b"scanAAAAAAA", b"scan\xe9AAAAAA", 1)
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(ValueError, match=r"latin1\.tsv: line 2: field 1 is not UTF-8 text"):
        DataDir(tmp_path).features("tsv", path)


def test_hdf5_dataset_of_strings_names_dataset(tmp_path, rows):
    path = tmp_path / "strings.h5"
    with h5py.File(path, "w") as handle:
        for (scan, vp), x in list(rows.items())[:2]:
            handle.create_dataset(f"{scan}_{vp}", data=x)
        handle.create_dataset("scanBBBBBBB_w0", data=np.full((36, D), "0.5", dtype="S3"))
    with pytest.raises(
        ValueError, match=r"strings\.h5: dataset 'scanBBBBBBB_w0': holds \|S3 values, expected float"
    ):
        DataDir(tmp_path).features("hdf5", path)
