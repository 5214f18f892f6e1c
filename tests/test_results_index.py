"""docs/results/README.md is what paper_tables.results_index generates, and a results
directory without an entry is an error."""

from __future__ import annotations

import pytest

import paper_tables.results_index as index


def test_the_committed_index_is_current():
    assert index.main(["--check"]) == 0


def test_the_results_stay_within_their_weight_budget():
    size = index.tracked_megabytes()
    assert 1 < size < index.BUDGET_MB, f"docs/results/ tracks {size:.0f} MB (budget {index.BUDGET_MB} MB)"


def test_a_directory_without_an_entry_is_refused(tmp_path, monkeypatch):
    for name in index.ENTRIES:
        (tmp_path / name).mkdir()
    monkeypatch.setattr(index, "RESULTS", tmp_path)
    assert "## [real-transfer](real-transfer/)" in index.build()
    (tmp_path / "real-new-study").mkdir()
    with pytest.raises(ValueError, match=r"without an entry .*\['real-new-study'\]"):
        index.build()
    (tmp_path / "real-new-study").rmdir()
    (tmp_path / "real-scale").rmdir()
    with pytest.raises(ValueError, match=r"entries without a directory \['real-scale'\]"):
        index.build()


def test_provenance_reads_seeds_scales_and_revisions(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "release.json").write_text('{"git_revision": "0123456789abcdef+dirty", "config": {"seed": 2, "scale": "real"}}')
    (tmp_path / "env.json").write_text('{"scale": "smoke", "seeds": [0, 1], "runs": [{"git": {"revision": "fedcba9876", "dirty": false}}]}')
    (tmp_path / "results_val_unseen.json").write_text('[{"instr_id": "1_0", "trajectory": []}]')
    facts = index.provenance(tmp_path)
    assert facts == {"scales": ["real", "smoke"], "seeds": [0, 1, 2], "revisions": ["0123456+dirty", "fedcba9"]}
