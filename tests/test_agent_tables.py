"""Tables 4, 5, 6 and Figure 4: their claims on the paper's numbers, the choice of Figure 4's
episodes, agent runs in the run cache (keyed by the pre-training run they warm start from),
adopting a run trained outside the cache, and the four scripts end to end on the smoke world
with the real trainers (shrunk: this checks the plumbing, not learning)."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import matplotlib.image
import pytest

from altr.agents.config import AgentConfig
from altr.speaker.config import SpeakerConfig
from altr.training.runs import run_identity
from paper_tables import (
    figure4_trajectories,
    table2_ranked_augmentation,
    table4_leaderboard,
    table5_agent_pretraining,
    table6_encoders,
    warm_start,
)
from paper_tables.common import TableOptions
from paper_tables.paper_numbers import TABLE5_TASK_ABLATION, TABLE6_ENCODER_ABLATION
from paper_tables.run_cache import RunCache, pretrain_config


def paper_table5_spl() -> dict[str, float]:
    return {f"{agent}/{source}": table5_agent_pretraining.paper_row(agent, source)["val_unseen"]["SPL"]
            for agent in table5_agent_pretraining.AGENTS for source in table5_agent_pretraining.SOURCES}


def test_table5_claims_hold_on_the_papers_numbers_and_fail_when_reversed():
    paper = paper_table5_spl()
    assert all(c.paper_holds and c.ours_holds for c in table5_agent_pretraining.table5_checks(paper))
    flipped = {**paper, "rcm/CMA+NVS": paper["rcm/none"] - 1.0, "sf/NVS": paper["sf/none"] + 1.0}
    verdicts = {c.claim: c.ours_holds for c in table5_agent_pretraining.table5_checks(flipped)}
    assert [k for k, v in verdicts.items() if not v] == [
        "Speaker-Follower: NVS alone does not help (no pre-training beats NVS, SPL; judged strictly)",
        "RCM: CMA+NVS warm start beats no pre-training (SPL)"]
    # strict: a tie is not "no pre-training beats NVS"
    tie = {**paper, "rcm/NVS": paper["rcm/none"]}
    verdicts = {c.claim: c.ours_holds for c in table5_agent_pretraining.table5_checks(tie)}
    assert not verdicts["RCM: NVS alone does not help (no pre-training beats NVS, SPL; judged strictly)"]


def test_table6_claim_needs_both_encoders_to_beat_each_single_one():
    paper = {name: TABLE6_ENCODER_ABLATION[key]["val_unseen"]["SPL"] for name, _, key in table6_encoders.ROWS}
    assert all(c.ours_holds for c in table6_encoders.table6_checks(paper))
    ours = {**paper, "language only": paper["both"] + 0.1}
    claim = table6_encoders.table6_checks(ours)[0]
    assert not claim.ours_holds and claim.ours_margin == pytest.approx(-0.1)


def test_each_row_of_table5_gets_the_papers_numbers_for_its_agent_and_tasks():
    # Val-unseen SPL of the paper's Table 5 as printed, row by row (the rows this script writes):
    # a source name read as the wrong tasks, or an agent as the other, gives another column.
    printed = {"sf": [29.0, 26.8, 20.9, 31.2], "rcm": [32.7, 42.0, 20.6, 43.0]}
    got = {agent: [table5_agent_pretraining.paper_row(agent, source)["val_unseen"]["SPL"]
                   for source in table5_agent_pretraining.SOURCES] for agent in table5_agent_pretraining.AGENTS}
    assert table5_agent_pretraining.SOURCES == ("none", "CMA", "NVS", "CMA+NVS")
    assert got == printed
    rows = [table5_agent_pretraining.paper_row(a, s) for a in printed for s in table5_agent_pretraining.SOURCES]
    assert len({id(row) for row in rows}) == len(TABLE5_TASK_ABLATION), "every row of the paper, each once"


def test_figure4_outcomes_and_the_choice_of_episodes():
    assert figure4_trajectories.outcome(False, True) == "ALTR only"
    assert figure4_trajectories.outcome(True, True) == "both"
    assert figure4_trajectories.outcome(True, False) == "baseline only"
    assert figure4_trajectories.outcome(False, False) == "neither"
    outcomes = ["neither", "both", "ALTR only", "baseline only", "both", "ALTR only"]
    # One of each class in turn (ALTR only, baseline only, both), "neither" last.
    assert figure4_trajectories.choose_examples(outcomes, 3) == [2, 3, 1]
    assert figure4_trajectories.choose_examples(outcomes, 6) == [2, 3, 1, 5, 4, 0]
    assert figure4_trajectories.choose_examples(outcomes, 9) == [2, 3, 1, 5, 4, 0]
    # Episodes 2 and 5 share a path: the other classes' paths come before the repeat.
    paths = [10, 11, 12, 13, 14, 12]
    assert figure4_trajectories.choose_examples(outcomes, 3, paths) == [2, 3, 1]
    assert figure4_trajectories.choose_examples(outcomes, 6, paths) == [2, 3, 1, 4, 5, 0]


def test_the_full_rate_control_trains_warm_encoders_at_the_new_layers_rate():
    from paper_tables.agent_runs import agent_config, full_rate_warm_start
    from paper_tables.run_cache import RunRecord

    options = TableOptions(data_dir=Path("/d"), out=Path("/o"), cache_dir=Path("/c"), scale="real")
    source = RunRecord(key="k", label="x", checkpoint=Path("/c/k/checkpoint.pt"), val_auc={}, wall_s=0.0,
                       reused=True, config={}, git={}, summary={})
    paper_rates = agent_config(options, "rcm", "both", source, 0)
    control = agent_config(options, "rcm", "both", source, 0, **full_rate_warm_start(options))
    assert paper_rates.lr_pretrained == paper_rates.lr / 10
    assert control.lr_pretrained == control.lr == paper_rates.lr
    assert dataclasses.replace(control, lr_pretrained=paper_rates.lr_pretrained) == paper_rates


def test_agent_run_key_follows_the_pretraining_run_not_the_cache_location(tmp_path):
    def cfg(pretrained: str) -> AgentConfig:
        return AgentConfig.preset("smoke", warm_start="both", pretrained=pretrained, data_dir="d", out_dir="o")

    a, b = tmp_path / "a", tmp_path / "b"
    assert run_identity(cfg(str(a / "k1")), a) == run_identity(cfg(str(b / "k1")), b)
    assert run_identity(cfg(str(a / "k1")), a) != run_identity(cfg(str(a / "k2")), a)
    outside = str(tmp_path / "elsewhere" / "k1")
    assert run_identity(cfg(outside), a) != run_identity(cfg(str(a / "k1")), a)


class ShrunkRuns(RunCache):
    """The run cache with every agent and speaker run shrunk to a few steps and validation
    instructions."""

    batches: list[list[str]]  # the labels of each request, in order

    def runs(self, items):  # `run` is `runs` of one item
        self.batches = [*getattr(self, "batches", []), [label for _, label in items]]
        return super().runs([(self.shrunk(cfg), label) for cfg, label in items])

    @staticmethod
    def shrunk(cfg):
        if isinstance(cfg, AgentConfig):
            cfg = dataclasses.replace(cfg, steps=8, batch_size=4, log_every=4, checkpoint_every=8, bc_warmup_steps=4,
                                      val_max_instructions=10, progress=False)
        if isinstance(cfg, SpeakerConfig):
            cfg = dataclasses.replace(cfg, steps=6, batch_size=4, log_every=2, checkpoint_every=6, val_max_paths=6,
                                      max_decode_len=12, progress=False)
        return cfg


def tiny_pretraining(options, tasks, negatives):
    cfg = pretrain_config(options, tasks, negatives)
    return dataclasses.replace(cfg, steps=4, batch_instructions=4, log_every=2, checkpoint_every=4,
                               val_max_instructions=8, progress=False)


@pytest.fixture(scope="module")
def agent_tables(smoke_data_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("agent_tables")
    options = TableOptions(data_dir=smoke_data_dir, out=root, cache_dir=root / "runs", scale="smoke", device="cpu",
                           seeds=(0, 1))
    cache = ShrunkRuns(options.cache_dir, make_config=tiny_pretraining)
    results = {}
    for module in (table5_agent_pretraining, table6_encoders, table4_leaderboard, figure4_trajectories,
                   warm_start, table2_ranked_augmentation):
        results[module.NAME] = module.run(dataclasses.replace(options, out=root / module.NAME), cache)
    return results, cache


def test_table5_trains_every_agent_and_source_per_seed(agent_tables):
    results, cache = agent_tables
    table = results["table5"]
    assert [(r["agent"], r["pre-training"]) for r in table.rows] == [
        (a, s) for a in ("Speaker-Follower", "RCM") for s in ("none", "CMA", "NVS", "CMA+NVS")]
    for row in table.rows:
        assert row["n_seeds"] == 2 and len(row["run_keys"].split()) == 2
        for split in ("val_seen", "val_unseen"):
            assert 0.0 <= row[f"ours_{split}_SR"] <= 100.0 and row[f"ours_{split}_PL"] >= 0.0
    assert len(table.checks) == 4
    with table.files["csv"].open() as handle:
        assert len(list(csv.DictReader(handle))) == 8
    assert "seen SPL" in table.files["markdown"].read_text()


def test_table6_shares_its_none_and_both_rows_with_table5(agent_tables):
    results, _ = agent_tables
    t5 = {(r["agent"], r["pre-training"]): r["run_keys"] for r in results["table5"].rows}
    t6 = {r["encoders warm-started"]: r["run_keys"] for r in results["table6"].rows}
    assert t6["neither"] == t5[("RCM", "none")] and t6["both"] == t5[("RCM", "CMA+NVS")]
    assert len({t6["visual only"], t6["language only"], t6["both"], t6[table6_encoders.FULL_RATE]}) == 4
    full_rate = [r for r in results["table6"].rows if r["encoders warm-started"] == table6_encoders.FULL_RATE]
    assert full_rate[0]["paper_val_unseen_SPL"] is None, "our control has no paper number"
    reused = {r["label"]: r["reused"] for r in results["table6"].runs}
    assert reused["rcm/warm-none/seed0"] and not reused["rcm/warm-CMA+NVS-visual/seed0"]


def test_warm_start_table_is_table6s_neither_and_both_rows_without_training(agent_tables):
    results, _ = agent_tables
    t6 = {r["encoders warm-started"]: r["run_keys"] for r in results["table6"].rows}
    table = results["warm_start"]
    assert [r["encoders warm-started"] for r in table.rows] == ["neither", "both"]
    assert [r["run_keys"] for r in table.rows] == [t6["neither"], t6["both"]]
    assert all(run["reused"] for run in table.runs), "every run of this table is one of Table 6's"
    assert table.checks[0].paper_holds and table.rows[1]["paper_val_unseen_SPL"] == 43.0


def test_table4_lists_the_leaderboard_beside_ours_and_writes_a_test_submission(agent_tables, smoke_data_dir):
    from altr.data import DataDir

    results, cache = agent_tables
    table = results["table4"]
    ours = [r for r in table.rows if r["source"] == "ours"]
    assert [r["agent"] for r in ours] == [table4_leaderboard.RANDOM_WALK, "RCM, no pre-training (ours)",
                                          "ALTR, R2R train only (ours)", table4_leaderboard.ALTR_ROW]
    assert all(r["split"] == "val_unseen" for r in ours)
    runs = {r["label"]: r for r in table.runs}
    assert set(runs) == {"rcm/warm-none/seed0", "rcm/warm-CMA+NVS/seed0", "rcm/warm-CMA+NVS/train+aug/seed0"}
    # Asked of the cache in one request, so that --jobs processes train them side by side.
    assert any(set(runs) <= set(batch) for batch in cache.batches)
    augmented = [r for r in cache.used if r.label == "rcm/warm-CMA+NVS/train+aug/seed0"][0]
    train_data = augmented.config["train_data"]
    assert train_data[0] == "train" and Path(train_data[1]).is_file() and len(train_data) == 2
    assert Path(train_data[1]).parent == [r for r in cache.used if r.kind == "speaker"][0].run_dir
    assert augmented.config["warm_start"] == "both"
    n_pairs = sum(len(r["instructions"]) for r in json.loads(Path(train_data[1]).read_text()))
    n_train = len(DataDir(smoke_data_dir).instructions("train"))
    assert list(augmented.config["train_data_repeats"]) == [max(1, n_pairs // n_train), 1]  # about half human
    assert all(r["split"] == "test" for r in table.rows if r["source"] == "paper")
    submission = json.loads(table.files["submission"].read_text())
    test_ids = {i.instr_id for i in DataDir(smoke_data_dir).instructions("test")}
    assert {item["instr_id"] for item in submission} == test_ids
    assert all(len(step) == 3 for item in submission for step in item["trajectory"])


def test_figure4_draws_the_chosen_episodes_and_counts_all_outcomes(agent_tables):
    results, _ = agent_tables
    figure = results["figure4"]
    counts = {r["outcome"]: r["episodes"] for r in figure.rows}
    assert set(counts) == set(figure4_trajectories.OUTCOMES)
    assert sum(counts.values()) == 10  # the shrunk runs validate on the first 10 instructions
    image = matplotlib.image.imread(figure.files["figure"])
    assert image.ndim == 3 and image.shape[0] > 100
    examples = json.loads((figure.files["figure"].parent / "figure4_examples.json").read_text())
    assert len(examples) == figure4_trajectories.DEFAULT_EXAMPLES
    order = [figure4_trajectories.OUTCOMES.index(e["outcome"]) for e in examples]
    assert order == sorted(order)
    for e in examples:
        assert e["paths"]["reference"][0] == e["paths"]["baseline"][0] == e["paths"]["altr"][0]


def test_adopting_an_outside_run_checks_its_config(smoke_data_dir, tmp_path):
    from altr.pretrain import train

    options = TableOptions(data_dir=smoke_data_dir, out=tmp_path, cache_dir=tmp_path / "cache", scale="smoke",
                           device="cpu")
    cfg = dataclasses.replace(tiny_pretraining(options, ("cma", "nvs"), ("ps", "pr", "rw")),
                              out_dir=str(tmp_path / "outside"))
    trained = train(cfg)
    cache = RunCache(options.cache_dir)
    record = cache.adopt(cfg, tmp_path / "outside", label="cma+nvs")
    assert record.key == run_identity(cfg, options.cache_dir)
    assert record.val_auc == pytest.approx(trained.val_auc) and record.run_dir == (tmp_path / "outside").resolve()
    again = RunCache(options.cache_dir, train_fn=lambda c: pytest.fail("an adopted run is not retrained"))
    assert again.run(cfg, "cma+nvs").reused
    with pytest.raises(ValueError, match="seed=0 .table: 3"):
        cache.adopt(dataclasses.replace(cfg, seed=3), tmp_path / "outside", label="x")
    with pytest.raises(FileNotFoundError, match="no result.json"):
        cache.adopt(cfg, tmp_path / "nowhere", label="x")


def test_exported_runs_keep_the_results_file_and_drop_machine_paths(agent_tables, tmp_path):
    from paper_tables import export_runs

    results, cache = agent_tables
    both = next(r for r in results["table6"].rows if r["encoders warm-started"] == "both")
    keys = both["run_keys"].split()
    pairs = [f"{key}=altr-seed{seed}" for seed, key in enumerate(keys)]
    assert export_runs.main(["--cache", str(cache.root), "--out", str(tmp_path), *pairs]) == 0
    summaries = [json.loads((tmp_path / f"altr-seed{seed}.json").read_text()) for seed in range(len(keys))]
    assert [s["key"] for s in summaries] == keys
    spl = [s["val_metrics"]["val_unseen/SPL"] for s in summaries]
    assert sum(spl) / len(spl) == pytest.approx(both["ours_val_unseen_SPL"]), "the table's numbers are the runs'"
    for summary in summaries:
        assert not set(export_runs.MACHINE_PATHS) & set(summary["config"]), "no machine paths in what is published"
        assert summary["config"]["pretrained_run_key"], "a warm-started run names the run it started from"
    copied = (tmp_path / "altr-seed0.results_val_unseen.json").read_bytes()
    assert copied == (cache.root / keys[0] / "results_val_unseen.json").read_bytes()
    augmented = next(r for r in results["table4"].runs if r["label"].endswith("train+aug/seed0"))
    assert export_runs.main(["--cache", str(cache.root), "--out", str(tmp_path), f"{augmented['key']}=aug"]) == 0
    text = (tmp_path / "aug.json").read_text()
    assert str(cache.root) not in text, "the augmented file is named, not located"
    assert json.loads(text)["config"]["train_data"][0] == "train"
    with pytest.raises(SystemExit):
        export_runs.main(["--cache", str(cache.root), "--out", str(tmp_path), "0123456789abcdef=missing"])


def test_table2_trains_rcm_on_each_ranked_subset_and_its_controls(agent_tables):
    from altr.data.records import load_split_file

    results, cache = agent_tables
    table = results["table2"]
    strategies = list(table2_ranked_augmentation.STRATEGIES)
    assert [(r["size"], r["strategy"]) for r in table.rows] == [(s, k) for s in ("1%", "2%") for k in strategies]
    assert [c.claim for c in table.checks] == [f"CMA's top {p}% beats its bottom {p}% (SPL)" for p in (1, 2)]
    assert all(c.paper_holds for c in table.checks)
    runs = [r for r in cache.used if r.label.startswith("rcm/aug-")]
    assert len({r.key for r in runs}) == 16, "8 subsets x 2 seeds, each its own run"
    subsets = {}
    for record in runs:
        (path,) = record.config["train_data"]  # no human instructions, as the paper
        assert record.config["warm_start"] == "none"
        subsets[record.label.rsplit("/", 1)[0]] = load_split_file(Path(path))
    for row in table.rows:
        pct = row["size"].rstrip("%")
        assert len(subsets[f"rcm/aug-{row['strategy'].replace(' ', '-')}-{pct}pct"]) == row["pairs"]
    for pct in (1, 2):
        top, bottom = (subsets[f"rcm/aug-{s}-{pct}pct"] for s in ("top", "bottom"))
        assert not {r.path_id for r in top} & {r.path_id for r in bottom}
    quality = table.files["quality"].read_text().splitlines()
    assert quality[0].startswith("ranker,spearman_vs_quality") and len(quality) == 4


def test_table2_subsets_hold_the_highest_and_lowest_cma_scores(agent_tables, smoke_data_dir):
    import numpy as np

    from paper_tables import augmented_data

    _, cache = agent_tables
    options = TableOptions(data_dir=smoke_data_dir, out=cache.root, cache_dir=cache.root, scale="smoke", device="cpu")
    aug = augmented_data.augmented_set(options, cache)
    cma_files = list((cache.root / augmented_data.SCORES_DIR / aug.digest).glob("cma-*.npy"))
    assert len(cma_files) == 1
    scores = np.load(cma_files[0])
    assert scores.shape == (len(aug),) and np.isfinite(scores).all()
    n = 20
    chosen = table2_ranked_augmentation.subsets(augmented_data.ranked_indices(scores),
                                                np.arange(len(aug)), n, len(aug))
    assert min(scores[chosen["top"]]) >= np.sort(scores)[-n]
    assert max(scores[chosen["bottom"]]) <= np.sort(scores)[n - 1]
    again = table2_ranked_augmentation.subsets(np.arange(len(aug)), np.arange(len(aug)), n, len(aug))
    assert (again["random"] == chosen["random"]).all(), "the random control is seeded"
    from altr.data.records import load_split_file

    results, _ = agent_tables
    order = augmented_data.ranked_indices(scores)
    for row in results["table2"].rows:  # the files the table's agents trained on
        if row["strategy"] not in ("top", "bottom"):
            continue
        label = f"rcm/aug-{row['strategy']}-{row['size'].rstrip('%')}pct/seed0"
        (path,) = next(r for r in cache.used if r.label == label).config["train_data"]
        n = row["pairs"]
        expected = order[:n] if row["strategy"] == "top" else order[len(aug) - n:]
        assert {r.path_id for r in load_split_file(Path(path))} == {aug.records[i].path_id for i in expected}
