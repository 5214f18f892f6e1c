"""The transfer verdicts: rows gathered from released run names, every warm row paired with
its agent's cold row, and the committed VERDICT.md what the released runs give."""

from __future__ import annotations

import json

import pytest

from paper_tables import transfer_verdict


def _release(folder, name):
    (folder / name).mkdir(parents=True)
    (folder / name / "release.json").write_text(json.dumps({"val_metrics": {}}))


def test_rows_and_comparisons_follow_the_run_names(tmp_path):
    transfer, baseline = tmp_path / "transfer", tmp_path / "baseline"
    for name in ("rcm-seed1", "rcm-seed0", "sf-seed0", "rcm-imitation-only-seed0"):
        _release(baseline, name)
    for name in ("rcm-both-paper-seed1", "rcm-both-paper-seed0", "rcm-none-lr1e-4-seed0", "pretrain-cma-nvs-seed0",
                 "rcm-both-frozen-seed0", "rcm-none-frozen-seed0"):
        _release(transfer, name)
    rows = transfer_verdict.collect_rows(transfer, baseline)
    assert {k: [p.name for p in v] for k, v in rows.items()} == {
        "rcm-both-frozen": ["rcm-both-frozen-seed0"], "rcm-both-paper": ["rcm-both-paper-seed0", "rcm-both-paper-seed1"],
        "rcm-none": ["rcm-seed0", "rcm-seed1"], "rcm-none-frozen": ["rcm-none-frozen-seed0"],
        "rcm-none-lr1e-4": ["rcm-none-lr1e-4-seed0"], "sf-none": ["sf-seed0"]}
    assert transfer_verdict.comparisons(rows) == [
        ("rcm-both-frozen", "rcm-none-frozen", "rcm-both-frozen beats rcm-none-frozen (the frozen-encoder probe)"),
        ("rcm-both-paper", "rcm-none", "rcm-both-paper beats rcm-none"),
        ("rcm-both-paper", "rcm-none-lr1e-4", "rcm-both-paper beats rcm-none-lr1e-4 (both at the paper recipe's rate)")]
    assert transfer_verdict.row_label("rcm-cma-same-lr") == (
        "RCM, warm start: both encoders from CMA alone: every parameter at the cold rate")


def test_a_both_row_meets_each_part_of_it_and_a_one_change_recipe_meets_split_lr(tmp_path):
    transfer, baseline = tmp_path / "transfer", tmp_path / "baseline"
    _release(baseline, "rcm-seed0")
    for name in ("rcm-both-same-lr-seed0", "rcm-nvs-same-lr-seed0", "rcm-language-same-lr-seed0", "rcm-visual-paper-seed0",
                 "rcm-both-split-lr-seed0", "rcm-both-with-projections-seed0"):
        _release(transfer, name)
    pairs = [(a, b) for a, b, _ in transfer_verdict.comparisons(transfer_verdict.collect_rows(transfer, baseline))]
    assert pairs == [("rcm-both-same-lr", "rcm-none"), ("rcm-both-split-lr", "rcm-none"),
                     ("rcm-both-with-projections", "rcm-none"), ("rcm-language-same-lr", "rcm-none"),
                     ("rcm-nvs-same-lr", "rcm-none"), ("rcm-visual-paper", "rcm-none"),
                     ("rcm-both-same-lr", "rcm-nvs-same-lr"), ("rcm-both-same-lr", "rcm-language-same-lr"),
                     ("rcm-both-with-projections", "rcm-both-split-lr")]


def test_a_row_on_augmented_pairs_meets_the_cold_agent_and_the_same_row_on_train_alone(tmp_path):
    transfer, baseline = tmp_path / "transfer", tmp_path / "baseline"
    _release(baseline, "rcm-seed0")
    for name in ("rcm-both-same-lr-seed0", "rcm-both-same-lr-aug-seed0", "rcm-both-paper-aug-seed0", "rcm-none-aug-seed0"):
        _release(transfer, name)
    rows = transfer_verdict.collect_rows(transfer, baseline)
    assert [p.name for p in rows["rcm-both-same-lr-aug"]] == ["rcm-both-same-lr-aug-seed0"]
    assert transfer_verdict.comparisons(rows) == [
        ("rcm-both-paper-aug", "rcm-none", "rcm-both-paper-aug beats rcm-none"),
        ("rcm-both-same-lr", "rcm-none", "rcm-both-same-lr beats rcm-none"),
        ("rcm-both-same-lr-aug", "rcm-none", "rcm-both-same-lr-aug beats rcm-none"),
        ("rcm-both-paper-aug", "rcm-none-aug", "rcm-both-paper-aug beats rcm-none-aug (both on train + augmented pairs)"),
        ("rcm-both-same-lr-aug", "rcm-both-same-lr", "rcm-both-same-lr-aug beats rcm-both-same-lr (the augmented pairs apart)"),
        ("rcm-both-same-lr-aug", "rcm-none-aug", "rcm-both-same-lr-aug beats rcm-none-aug (both on train + augmented pairs)"),
        ("rcm-none-aug", "rcm-none", "rcm-none-aug beats rcm-none (the augmented pairs apart)")]
    assert transfer_verdict.row_label("rcm-both-same-lr-aug") == (
        "RCM, warm start: both encoders from CMA+NVS: every parameter at the cold rate, "
        "on R2R train + the speaker's augmented pairs (Table 4)")


def test_a_pre_training_variant_meets_the_papers_cma_nvs_run_under_the_same_recipe(tmp_path):
    transfer, baseline = tmp_path / "transfer", tmp_path / "baseline"
    _release(baseline, "rcm-seed0")
    for name in ("rcm-both-same-lr-seed0", "rcm-psheavy-same-lr-seed0", "rcm-psheavy-paper-seed0", "rcm-ps9-same-lr-seed0",
                 "rcm-ps9long-same-lr-seed0"):
        _release(transfer, name)
    pairs = [(a, b) for a, b, _ in transfer_verdict.comparisons(transfer_verdict.collect_rows(transfer, baseline))]
    assert pairs == [("rcm-both-same-lr", "rcm-none"), ("rcm-ps9-same-lr", "rcm-none"), ("rcm-ps9long-same-lr", "rcm-none"),
                     ("rcm-psheavy-paper", "rcm-none"), ("rcm-psheavy-same-lr", "rcm-none"),
                     ("rcm-ps9-same-lr", "rcm-both-same-lr"), ("rcm-ps9-same-lr", "rcm-psheavy-same-lr"),
                     ("rcm-ps9long-same-lr", "rcm-ps9-same-lr"), ("rcm-psheavy-same-lr", "rcm-both-same-lr")]
    for variant in ("rcm-psheavy-same-lr", "rcm-ps9long-same-lr"):
        assert transfer_verdict.paper_row(variant) == transfer_verdict.paper_row("rcm-both-same-lr")


def test_each_row_shows_the_papers_row_of_the_same_warm_start():
    from paper_tables.paper_numbers import TABLE5_TASK_ABLATION, TABLE6_ENCODER_ABLATION

    assert transfer_verdict.paper_row("sf-nvs-same-lr") == TABLE5_TASK_ABLATION[("speaker_follower", False, True)]
    assert transfer_verdict.paper_row("rcm-none-lr1e-4") == TABLE5_TASK_ABLATION[("rcm", False, False)]
    assert transfer_verdict.paper_row("rcm-language-same-lr") == TABLE6_ENCODER_ABLATION[(False, True)]
    assert transfer_verdict.paper_row("rcm-visual-same-lr")["val_unseen"]["SR"] == 42.5
    assert transfer_verdict.paper_row("rcm-both-frozen") is None  # the paper has no probe
    assert transfer_verdict.paper_row("sf-language-same-lr") is None  # its Table 6 is RCM's


def test_the_committed_verdicts_are_what_the_released_runs_give(real_data_dir):
    assert transfer_verdict.main(["--data-dir", str(real_data_dir), "--check"]) == 0


def test_a_row_with_the_agents_view_dropout_meets_the_same_row_with_pretrainings(tmp_path):
    transfer, baseline = tmp_path / "transfer", tmp_path / "baseline"
    _release(baseline, "rcm-seed0")
    for name in ("rcm-both-same-lr-seed0", "rcm-both-same-lr-agent-dropout-seed0"):
        _release(transfer, name)
    assert transfer_verdict.comparisons(transfer_verdict.collect_rows(transfer, baseline)) == [
        ("rcm-both-same-lr", "rcm-none", "rcm-both-same-lr beats rcm-none"),
        ("rcm-both-same-lr-agent-dropout", "rcm-none", "rcm-both-same-lr-agent-dropout beats rcm-none"),
        ("rcm-both-same-lr-agent-dropout", "rcm-both-same-lr", "rcm-both-same-lr-agent-dropout beats rcm-both-same-lr "
         "(the view dropout apart: the cold agent's 0.1 against pre-training's 0.3)")]
    assert transfer_verdict.row_label("rcm-both-same-lr-aug-agent-dropout") == (
        "RCM, warm start: both encoders from CMA+NVS: every parameter at the cold rate, "
        "on R2R train + the speaker's augmented pairs (Table 4), views dropped at the cold agent's rate "
        "(0.1, not pre-training's 0.3)")
    assert transfer_verdict.paper_row("rcm-both-frozen-agent-dropout") is None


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
