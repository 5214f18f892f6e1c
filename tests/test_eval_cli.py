"""`python -m altr.eval`: the official results format in, aggregate metrics as JSON out, and
a clear message (exit status 1) for every kind of bad results file or split."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from altr.eval.__main__ import main

KEYS = ["PL", "NE", "SR", "OSR", "SPL", "nDTW", "SDTW", "CLS"]


def test_cli_prints_the_reference_numbers_for_the_random_agent(real_data_dir):
    fixture = real_data_dir / "eval_fixtures" / "val_seen_random_agent.json"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "altr.eval",
            str(fixture),
            "--split",
            "val_seen",
            "--data-dir",
            str(real_data_dir),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    metrics = json.loads(done.stdout)
    assert list(metrics) == KEYS
    got = {
        k: round(metrics[k], 2 if k in ("PL", "NE") else 1)
        for k in ("PL", "NE", "SR", "OSR", "SPL")
    }
    assert got == {"PL": 9.64, "NE": 9.46, "SR": 15.6, "OSR": 21.1, "SPL": 14.4}


@pytest.mark.parametrize(("agent", "sr"), [("stop", 0.0), ("shortest", 100.0)])
def test_cli_in_process(real_data_dir, capsys, agent, sr):
    fixture = real_data_dir / "eval_fixtures" / f"val_seen_{agent}_agent.json"
    assert main([str(fixture), "--split", "val_seen", "--data-dir", str(real_data_dir)]) == 0
    assert json.loads(capsys.readouterr().out)["SR"] == sr


def run_bad(real_data_dir: Path, capsys, results_path: Path, split: str = "val_seen") -> str:
    code = main([str(results_path), "--split", split, "--data-dir", str(real_data_dir)])
    assert code == 1
    return capsys.readouterr().err


def fixture_items(real_data_dir: Path) -> list[dict]:
    return json.loads((real_data_dir / "eval_fixtures" / "val_seen_random_agent.json").read_text())


def test_missing_instructions_are_listed(real_data_dir, capsys, tmp_path):
    items = fixture_items(real_data_dir)
    dropped = [items[3]["instr_id"], items[700]["instr_id"]]
    kept = [it for it in items if it["instr_id"] not in dropped]
    (tmp_path / "r.json").write_text(json.dumps(kept))
    err = run_bad(real_data_dir, capsys, tmp_path / "r.json")
    assert "missing 2 of the 1021 instructions of val_seen" in err
    assert all(i in err for i in dropped)


def test_test_split_is_refused(real_data_dir, capsys, tmp_path):
    (tmp_path / "r.json").write_text("[]")
    err = run_bad(real_data_dir, capsys, tmp_path / "r.json", split="test")
    assert "test split has no goals" in err and "leaderboard" in err


def test_bad_results_files(real_data_dir, capsys, tmp_path):
    items = fixture_items(real_data_dir)
    cases = {
        "not json": ("{oops", "malformed JSON"),
        "not a list": ('{"a": 1}', "expected a list"),
        "pose length": (
            json.dumps([dict(items[0], trajectory=[items[0]["trajectory"][0][:2]])] + items[1:]),
            f"instr_id '{items[0]['instr_id']}' step 0: expected [viewpoint, heading, elevation]",
        ),
        "nan heading": (
            json.dumps(
                [dict(items[0], trajectory=[[items[0]["trajectory"][0][0], float("nan"), 0.0]])]
                + items[1:]
            ),
            "heading must be a finite number",
        ),
        "duplicate": (json.dumps(items + items[:1]), "appears more than once"),
        "empty trajectory": (
            json.dumps([dict(items[0], trajectory=[])] + items[1:]),
            f"instr_id '{items[0]['instr_id']}': empty trajectory",
        ),
    }
    for name, (text, message) in cases.items():
        path = tmp_path / f"{name.replace(' ', '_')}.json"
        path.write_text(text)
        err = run_bad(real_data_dir, capsys, path)
        assert message in err, (name, err)
        assert str(path) in err or "instructions" in err, (name, err)


def test_non_edge_moves_and_unknown_viewpoints_name_scan_and_ids(real_data_dir, capsys, tmp_path):
    items = fixture_items(real_data_dir)
    first = items[0]["trajectory"][0]
    jump = [first, ["ghost-viewpoint", 0.0, 0.0]]
    (tmp_path / "r.json").write_text(json.dumps([dict(items[0], trajectory=jump)] + items[1:]))
    err = run_bad(real_data_dir, capsys, tmp_path / "r.json")
    assert f"episode '{items[0]['instr_id']}'" in err and "ghost-viewpoint" in err
    # a real viewpoint of the scan that is not a neighbour of the start
    split = json.loads((real_data_dir / "R2R" / "R2R_val_seen.json").read_text())
    record = next(r for r in split if f"{r['path_id']}_0" == items[0]["instr_id"])
    goal = record["path"][-1]
    (tmp_path / "j.json").write_text(
        json.dumps([dict(items[0], trajectory=[first, [goal, 0, 0]])] + items[1:])
    )
    err = run_bad(real_data_dir, capsys, tmp_path / "j.json")
    assert f"scan '{record['scan']}': '{first[0]}' -> '{goal}' is not an edge" in err


def test_missing_files(real_data_dir, capsys, tmp_path):
    err = run_bad(real_data_dir, capsys, tmp_path / "absent.json")
    assert "absent.json" in err
    (tmp_path / "r.json").write_text("[]")
    err = run_bad(real_data_dir, capsys, tmp_path / "r.json", split="val_nowhere")
    assert "R2R_val_nowhere.json" in err
    # a directory that is not in the R2R layout is a usage error naming the accepted forms
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "r.json"), "--split", "val_seen", "--data-dir", str(tmp_path)])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "no connectivity/" in err and "accepted forms" in err
