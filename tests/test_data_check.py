"""`python -m altr.data check`: passes on the real data with the known statistics, and fails,
naming file and record, on each kind of broken directory."""

from __future__ import annotations

import json
import os

import pytest

from altr.data.__main__ import main
from altr.data.check import check_data_dir


@pytest.fixture(scope="module")
def real_report(real_data_dir):
    return check_data_dir(real_data_dir)


def test_check_passes_on_real_data(real_report):
    assert real_report.ok, real_report.problems
    assert real_report.warnings == []


def test_check_statistics_of_real_data(real_report):
    stats = real_report.stats
    graphs = stats["graphs"]
    assert graphs["houses"] == 90 and graphs["nodes"] == 10567 and graphs["isolated_nodes"] == 8
    assert 3.5 < graphs["mean_degree"] < 5.0
    splits = stats["splits"]
    assert {name: (s["paths"], s["instructions"]) for name, s in splits.items()} == {
        "train": (4675, 14039),
        "val_seen": (340, 1021),
        "val_unseen": (783, 2349),
        "test": (1391, 4173),
    }
    # the shortest agent's PL on val_seen (REFERENCE.md) is the mean reference path length
    assert splits["val_seen"]["path_metres"]["mean"] == pytest.approx(10.19, abs=0.005)
    assert splits["val_unseen"]["paths_not_shortest"] == 8  # data/README.md
    assert splits["train"]["paths_not_shortest"] == 0
    assert splits["test"]["start_only"] and splits["train"]["path_edges"]["min"] >= 1
    assert 25 < splits["train"]["instruction_tokens"]["mean"] < 35
    assert stats["vocab_size"] == 991
    assert stats["features"]["path_viewpoints_covered"] > 7000


def test_cli_check_prints_summary_and_exits_zero(real_data_dir, capsys):
    assert main(["check", str(real_data_dir)]) == 0
    out = capsys.readouterr().out
    assert "split val_seen: 340 paths, 1021 instructions" in out and "vocabulary: 991 tokens" in out
    assert out.strip().endswith("OK")


def make_copy(real_data_dir, tmp_path, skip=()):
    """A data directory of links to the real one; the entries in `skip` are left out so the
    test can write broken versions of them."""
    root = tmp_path / "data"
    (root / "R2R").mkdir(parents=True)
    for entry in real_data_dir.iterdir():
        if entry.name not in ("R2R", *skip):
            (root / entry.name).symlink_to(entry)
    for entry in (real_data_dir / "R2R").iterdir():
        if f"R2R/{entry.name}" not in skip:
            (root / "R2R" / entry.name).symlink_to(entry)
    return root


def _write_split(real_data_dir, root, name, change):
    records = json.loads((real_data_dir / "R2R" / f"R2R_{name}.json").read_text())
    change(records)
    (root / "R2R" / f"R2R_{name}.json").write_text(json.dumps(records))
    return records


def _problems(root):
    report = check_data_dir(root)
    assert not report.ok
    return "\n".join(report.problems)


def test_path_that_is_not_a_walk_is_named(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_val_seen.json"])
    records = _write_split(
        real_data_dir,
        root,
        "val_seen",
        lambda r: r[5].update(path=[r[5]["path"][0], r[5]["path"][-1]]),
    )
    problems = _problems(root)
    assert (
        f"R2R_val_seen.json: record 5 (path_id {records[5]['path_id']}): path is not a walk"
        in problems
    )
    assert f"{records[5]['path'][0]!r} -> {records[5]['path'][-1]!r} is not an edge" in problems


def test_unknown_viewpoint_and_scan_are_named(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_val_seen.json"])

    def change(records):
        records[2]["path"][1] = "f" * 32
        records[4]["scan"] = "NoSuchScan0"

    _write_split(real_data_dir, root, "val_seen", change)
    problems = _problems(root)
    assert (
        f"record 2 (path_id {json.loads((real_data_dir / 'R2R' / 'R2R_val_seen.json').read_text())[2]['path_id']}): viewpoint '{'f' * 32}'"
        in problems
    )
    assert "record 4" in problems and "unknown scan 'NoSuchScan0'" in problems


def test_leaking_scans_are_problems(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_val_unseen.json"])
    train_scan = json.loads((real_data_dir / "R2R" / "R2R_train.json").read_text())[0]
    _write_split(
        real_data_dir, root, "val_unseen", lambda r: r.append(dict(train_scan, path_id=10**6))
    )
    assert "R2R_val_unseen.json: 1 scans are also training scans" in _problems(root)


def test_duplicate_path_id_and_malformed_split(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_val_seen.json", "R2R/R2R_test.json"])
    _write_split(real_data_dir, root, "val_seen", lambda r: r.append(r[0]))
    (root / "R2R" / "R2R_test.json").write_text('[{"scan": "x",')
    problems = _problems(root)
    assert (
        "R2R_val_seen.json: record 340" in problems
        and "duplicate path_id (first at record 0)" in problems
    )
    assert "R2R_test.json: malformed JSON at line 1" in problems


def test_missing_vocab_and_features_are_problems(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/train_vocab.txt", "REVERIE"])
    bbox = root / "REVERIE" / "BBox"
    bbox.mkdir(parents=True)
    real_bbox = real_data_dir / "REVERIE" / "BBox"
    gone = json.loads((real_data_dir / "R2R" / "R2R_val_seen.json").read_text())[0]
    missing_name = f"{gone['scan']}_{gone['path'][0]}.json"
    for name in os.listdir(real_bbox):
        if name != missing_name:
            (bbox / name).symlink_to(real_bbox / name)
    problems = _problems(root)
    assert "train_vocab.txt: vocabulary file not found" in problems
    assert (
        f"no features for 1 path viewpoints, e.g. scan {gone['scan']!r} viewpoint {gone['path'][0]!r}"
        in problems
    )


def test_cli_check_exits_nonzero_naming_the_problem(real_data_dir, tmp_path, capsys):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_train.json"])
    assert main(["check", str(root)]) == 1
    out = capsys.readouterr().out
    assert "R2R_train.json: training split not found" in out and "FAILED" in out


def test_check_passes_on_generated_smoke_world(tmp_path):
    from altr.data.generate import generate_world

    root = generate_world(tmp_path / "smoke", "smoke", 0)
    report = check_data_dir(root)
    assert report.ok, report.problems
    assert report.stats["splits"]["train"]["paths"] > 0


def _needed_bbox(real_data_dir, record=0):
    item = json.loads((real_data_dir / "R2R" / "R2R_val_seen.json").read_text())[record]
    return f"{item['scan']}_{item['path'][0]}.json"


def test_unparsable_annotation_file_is_named(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["REVERIE"])
    bbox = root / "REVERIE" / "BBox"
    bbox.mkdir(parents=True)
    real_bbox = real_data_dir / "REVERIE" / "BBox"
    broken = _needed_bbox(real_data_dir)
    for name in os.listdir(real_bbox):
        if name != broken:
            (bbox / name).symlink_to(real_bbox / name)
    (bbox / broken).write_text('{"broken')
    problems = _problems(root)
    assert f"{bbox / broken}: malformed JSON at line 1" in problems


def test_malformed_room_index_is_named(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["regions"])
    regions = root / "regions"
    regions.mkdir()
    for entry in (real_data_dir / "regions").iterdir():
        if entry.name != "house_panos_gt.json":
            (regions / entry.name).symlink_to(entry)
    (regions / "house_panos_gt.json").write_text('{"broken')
    assert f"{regions / 'house_panos_gt.json'}: malformed JSON at line 1" in _problems(root)


def test_non_edge_after_staying_put_names_the_jump(real_data_dir, tmp_path):
    root = make_copy(real_data_dir, tmp_path, skip=["R2R/R2R_val_seen.json"])
    records = _write_split(
        real_data_dir,
        root,
        "val_seen",
        lambda r: r[7].update(path=[r[7]["path"][0], r[7]["path"][0], r[7]["path"][-1]]),
    )
    start, goal = records[7]["path"][0], records[7]["path"][-1]
    problems = _problems(root)
    assert f"record 7 (path_id {records[7]['path_id']}): path is not a walk" in problems
    assert f"step 1: {start!r} -> {goal!r} is not an edge" in problems
