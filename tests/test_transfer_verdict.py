"""The transfer verdicts: rows and comparisons read from the study's manifest (never from
run names), each row beside the paper's row it names, and the committed VERDICT.md what the
released runs give."""

from __future__ import annotations

import json

import pytest

from paper_tables import transfer_verdict
from paper_tables.paper_numbers import TABLE5_TASK_ABLATION, TABLE6_ENCODER_ABLATION, paper_row
from paper_tables.study import load_study


def _release(folder, name):
    (folder / name).mkdir(parents=True)
    (folder / name / "release.json").write_text(json.dumps({"val_metrics": {}}))


def test_rows_and_comparisons_are_the_manifests_whatever_the_run_names(tmp_path):
    study_dir, elsewhere = tmp_path / "study", tmp_path / "baselines"
    rows = {"pretrain": {"kind": "pretrain", "args": [], "seeds": [0]},
            "cold": {"args": [], "seeds": [0, 1, 2], "release": "../baselines/agent-{seed}"},
            "warm": {"args": [], "seeds": [0, 1], "pretrained": "pretrain", "release": "w{seed}"},
            "unrun": {"args": [], "seeds": [0]}}
    comparisons = [{"a": "warm", "b": "cold", "claim": "warm beats cold"},
                   {"a": "unrun", "b": "cold", "claim": "unrun beats cold"}]
    study_dir.mkdir()
    (study_dir / "study.json").write_text(json.dumps({"rows": rows, "comparisons": comparisons}))
    for folder, name in ((elsewhere, "agent-1"), (elsewhere, "agent-0"), (study_dir, "w1"), (study_dir, "pretrain-seed0"),
                         (study_dir, "rcm-both-paper-seed0")):  # a run the manifest does not declare is not a row
        _release(folder, name)
    study = load_study(study_dir)
    found = transfer_verdict.collect_rows(study)
    assert {k: [p.name for p in v] for k, v in found.items()} == {"cold": ["agent-0", "agent-1"], "warm": ["w1"]}
    assert transfer_verdict.comparisons(study, found) == [("warm", "cold", "warm beats cold")]


def test_every_released_run_of_the_transfer_study_is_a_row_of_its_manifest():
    study = load_study(transfer_verdict.TRANSFER_DIR)
    declared = {path.resolve() for row in study.rows.values() for _, path in study.released(row)}
    on_disk = {p.parent.resolve() for p in transfer_verdict.TRANSFER_DIR.glob("*/release.json")}
    assert on_disk <= declared, sorted(p.name for p in on_disk - declared)
    cold = study.rows["rcm-none"]
    assert [p.parent.name for _, p in study.released(cold)] == ["real-agents-line-of-sight"] * len(cold.seeds)
    assert all(c.a in study.rows and c.b in study.rows for c in study.comparisons) and study.comparisons


def test_each_row_names_the_papers_row_of_the_same_setting():
    study = load_study(transfer_verdict.TRANSFER_DIR)
    assert paper_row(study.rows["sf-nvs-same-lr"].paper) == TABLE5_TASK_ABLATION[("speaker_follower", False, True)]
    assert paper_row(study.rows["rcm-none-lr1e-4"].paper) == TABLE5_TASK_ABLATION[("rcm", False, False)]
    assert paper_row(study.rows["rcm-language-same-lr"].paper) == TABLE6_ENCODER_ABLATION[(False, True)]
    assert paper_row(study.rows["rcm-visual-same-lr"].paper)["val_unseen"]["SR"] == 42.5
    assert study.rows["rcm-both-frozen"].paper is None  # the paper has no probe
    for row in study.rows.values():
        if row.paper is not None:
            paper_row(row.paper)  # every reference resolves
    with pytest.raises(ValueError, match="expected table 5 with agent, cma, nvs or table 6 with image, language"):
        paper_row({"table": 6, "image": True})
    with pytest.raises(ValueError, match="Table 5 has no such row"):
        paper_row({"table": 5, "agent": "sf", "cma": True, "nvs": True})


def test_the_committed_verdicts_are_what_the_released_runs_give(real_data_dir):
    assert transfer_verdict.main(["--data-dir", str(real_data_dir), "--check"]) == 0


def test_the_readme_rows_are_written_from_the_verdicts(tmp_path):
    """The README's transfer rows come from verdict.json: change a comparison's interval there
    and the row changes; a README without the markers is refused."""
    from paper_tables import readme_verdict

    verdict = json.loads((transfer_verdict.TRANSFER_DIR / "verdict.json").read_text())
    rows = readme_verdict.table(verdict)
    altr = next(line for line in rows.splitlines() if line.startswith("| **ALTR"))
    same_lr = readme_verdict._find(verdict, "rcm-both-same-lr", "rcm-none")
    spl = same_lr["SPL_difference"]
    assert f"every parameter at the cold rate {spl['mean']:+.1f} [{spl['low']:+.1f}, {spl['high']:+.1f}]" in altr
    same_lr["SPL_difference"] = {**spl, "mean": 12.5, "low": 11.0, "high": 14.0}
    assert "every parameter at the cold rate +12.5 [+11.0, +14.0]" in readme_verdict.table(verdict)
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="verdict table"):
        readme_verdict.readme_with_verdicts(transfer_verdict.TRANSFER_DIR / "verdict.json", readme)
