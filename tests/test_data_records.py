"""Split files: counts of the real data, instruction ids, and errors that name the culprit."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from altr.data import DataDir, Instruction, PathRecord, RecordError

REAL_COUNTS = {  # paths, instructions, scans (data/README.md)
    "train": (4675, 14039, 61),
    "val_seen": (340, 1021, 56),
    "val_unseen": (783, 2349, 11),
    "test": (1391, 4173, 18),
}


@pytest.mark.parametrize("split", sorted(REAL_COUNTS))
def test_real_split_counts(real_data_dir, split):
    dd = DataDir(real_data_dir)
    records = dd.split(split)
    paths, instructions, scans = REAL_COUNTS[split]
    assert len(records) == paths
    assert len(dd.instructions(split)) == instructions
    assert len(dd.scans(split)) == scans
    assert all(isinstance(r, PathRecord) for r in records)


def test_real_records_fields(real_data_dir):
    dd = DataDir(real_data_dir)
    first = dd.split("train")[0]
    assert first.scan == "VLzqgDo317F" and first.path_id == 6250
    assert first.path[0] == "af3af33b0120469c9a00daa0d0b36799" and len(first.path) == 6
    assert first.distance == pytest.approx(11.66) and first.heading == pytest.approx(3.751)
    test = dd.split("test")
    assert all(len(r.path) == 1 for r in test)
    assert all(math.isnan(r.distance) for r in test)  # the test file has no distance field


def test_instruction_ids_follow_results_format(real_data_dir):
    dd = DataDir(real_data_dir)
    records = dd.split("val_seen")
    instructions = dd.instructions("val_seen")
    assert all(isinstance(i, Instruction) for i in instructions)
    first = records[0]
    mine = [i for i in instructions if i.path_id == first.path_id]
    assert [i.instr_id for i in mine] == [
        f"{first.path_id}_{k}" for k in range(len(first.instructions))
    ]
    assert [i.text for i in mine] == first.instructions
    assert len({i.instr_id for i in instructions}) == len(instructions)


def _copy_r2r(real_data_dir, tmp_path):
    root = tmp_path / "data"
    (root / "R2R").mkdir(parents=True)
    (root / "connectivity").symlink_to(real_data_dir / "connectivity")
    shutil.copy(real_data_dir / "R2R" / "R2R_val_seen.json", root / "R2R" / "R2R_val_seen.json")
    return root


def test_missing_split_names_file_and_present_splits(real_data_dir, tmp_path):
    dd = DataDir(_copy_r2r(real_data_dir, tmp_path))
    with pytest.raises(FileNotFoundError, match=r"R2R_train\.json.*val_seen"):
        dd.split("train")


def test_malformed_json_names_file_and_line(real_data_dir, tmp_path):
    root = _copy_r2r(real_data_dir, tmp_path)
    path = root / "R2R" / "R2R_val_seen.json"
    text = path.read_text()
    path.write_text(text[: len(text) // 2])  # truncated file
    with pytest.raises(RecordError, match=r"R2R_val_seen\.json: malformed JSON at line \d+"):
        DataDir(root).split("val_seen")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: r.pop("scan"), "missing key 'scan'"),
        (lambda r: r.update(path=[]), "'path' must be a non-empty list"),
        (lambda r: r.update(heading="north"), "'heading' must be a number"),
        (
            lambda r: r.update(instructions=["walk", ""]),
            r"instructions\[1\] must be a non-empty string",
        ),
        (lambda r: r.update(path_id="7"), "'path_id' must be an integer"),
        (lambda r: r.update(quality=1.5), r"'quality' must lie in \[0, 1\]"),
    ],
)
def test_bad_record_names_file_record_and_key(real_data_dir, tmp_path, change, message):
    root = _copy_r2r(real_data_dir, tmp_path)
    path = root / "R2R" / "R2R_val_seen.json"
    records = json.loads(path.read_text())
    change(records[3])
    path.write_text(json.dumps(records))
    with pytest.raises(RecordError, match=rf"R2R_val_seen\.json: record 3.*{message}"):
        DataDir(root).split("val_seen")


def test_augmented_fields_are_read(real_data_dir, tmp_path):
    root = _copy_r2r(real_data_dir, tmp_path)
    records = json.loads((root / "R2R" / "R2R_val_seen.json").read_text())[:2]
    records[0].update(quality=0.25, corruption="swap_direction")
    (root / "R2R" / "R2R_aug.json").write_text(json.dumps(records))
    aug = DataDir(root).split("aug")
    assert aug[0].quality == 0.25 and aug[0].corruption == "swap_direction"
    assert aug[1].quality is None
    assert DataDir(root).instructions("aug")[0].quality == 0.25


def test_duplicate_path_id_names_file_and_both_records(real_data_dir, tmp_path):
    root = _copy_r2r(real_data_dir, tmp_path)
    path = root / "R2R" / "R2R_val_seen.json"
    records = json.loads(path.read_text())
    records.insert(5, dict(records[1], instructions=["a different text"]))
    path.write_text(json.dumps(records))
    pid = records[1]["path_id"]
    message = rf"R2R_val_seen\.json: record 5 \(path_id {pid}\): duplicate path_id \(first at record 1\)"
    with pytest.raises(RecordError, match=message):
        DataDir(root).split("val_seen")
    # evaluation reads the split through the same loader (no instr_id may stand for two paths)
    from altr.eval.episodes import split_episodes

    with pytest.raises(RecordError, match=message):
        split_episodes(root, "val_seen")


def test_to_instructions_refuses_colliding_instr_ids(real_data_dir):
    from altr.data.records import to_instructions

    records = DataDir(real_data_dir).split("val_seen")[:3]
    with pytest.raises(RecordError, match=rf"records 0 and 3 share path_id {records[0].path_id}"):
        to_instructions([*records, records[0]])
