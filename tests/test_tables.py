"""Paper-table infrastructure on synthetic numbers: ordering checks, writers, the run cache
(with an injected fake trainer) and the Figure 3 plot. No training happens here."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from altr.training.config import RunConfig
from altr.training.runs import run_identity
from paper_tables import table1_negative_mining as table1
from paper_tables import table3_tasks as table3
from paper_tables.common import (
    TableOptions,
    TableResult,
    as_percent,
    chain,
    check_ordering,
    ordering_holds,
    ordering_margin,
    write_table,
)
from paper_tables.figure3_alignment import diagonality, plot_alignment
from paper_tables.paper_numbers import TABLE1_ROWS, TABLE1_VAL_UNSEEN_AUC, TABLE3_AUC
from paper_tables.run_cache import RunCache


@dataclass
class FakeConfig(RunConfig):
    """A pre-training-like config (paths as strings, like every RunConfig's)."""

    scale: str = "smoke"
    tasks: tuple[str, ...] = ("cma",)
    negatives: tuple[str, ...] = ("ps", "pr", "rw")

    def __post_init__(self) -> None:
        self.data_dir, self.out_dir = str(self.data_dir), str(self.out_dir)


class FakeTrainer:
    """Deterministic AUCs from the config, a real checkpoint file, and a call log."""

    def __init__(self):
        self.calls: list[FakeConfig] = []

    def __call__(self, cfg: FakeConfig):
        self.calls.append(cfg)
        Path(cfg.out_dir).mkdir(parents=True, exist_ok=True)
        checkpoint = Path(cfg.out_dir) / "model.pt"
        checkpoint.write_bytes(b"weights")
        auc = 0.5 + 0.1 * len(cfg.negatives) + 0.05 * ("nvs" in cfg.tasks) - 0.3 * (
            cfg.tasks == ("nvs",))
        history = [{"step": s, "loss": 1.0 / s, "pairs_per_s": 100.0, "data_s": 0.01,
                    "model_s": 0.1} for s in (1, 2)]
        return SimpleNamespace(checkpoint=checkpoint, history=history, wall_s=1.5,
                               val_auc={"val_seen": auc, "val_unseen": auc - 0.02})


def fake_config(options: TableOptions, tasks, negatives) -> FakeConfig:
    return FakeConfig(data_dir=options.data_dir, out_dir=options.cache_dir / "pending",
                      scale=options.scale, tasks=tuple(tasks), negatives=tuple(negatives),
                      seed=options.seed, device=options.device)


@pytest.fixture()
def options(tmp_path) -> TableOptions:
    return TableOptions(data_dir=tmp_path / "world", out=tmp_path / "out",
                        cache_dir=tmp_path / "runs", scale="smoke")


# ------------------------------------------------------------------------------ orderings


def test_ordering_holds_only_when_every_pair_wins_strictly():
    values = {"a": 3.0, "b": 2.0, "c": 1.0}
    assert ordering_holds(values, chain("a", "b", "c"))
    assert not ordering_holds(values, chain("a", "c", "b"))
    assert not ordering_holds({"a": 1.0, "b": 1.0}, chain("a", "b")), "a tie is not a win"
    assert ordering_margin(values, chain("a", "b", "c")) == pytest.approx(1.0)
    assert ordering_margin(values, [("c", "a")]) == pytest.approx(-2.0)


def test_ordering_rejects_missing_and_nan_values():
    with pytest.raises(KeyError, match="'z'"):
        ordering_margin({"a": 1.0}, [("a", "z")])
    with pytest.raises(ValueError, match="'b'"):
        ordering_margin({"a": 1.0, "b": math.nan}, [("a", "b")])
    with pytest.raises(ValueError):
        ordering_margin({"a": 1.0}, [])


def test_paper_numbers_satisfy_the_claims_the_tables_check():
    paper = {table1.row_name(r): TABLE1_VAL_UNSEEN_AUC[frozenset(r)] for r in TABLE1_ROWS}
    checks = {c.claim: c for c in table1.table1_checks({"val_seen": paper, "val_unseen": paper})}
    assert checks["each pair beats both of its singles"].paper_holds
    assert checks["all three beat every single"].paper_holds
    # PS+PR (72.1) beats all three (72.0) in the paper: the check must say so.
    assert not checks["all three beat every pair"].paper_holds
    assert checks["all three beat every pair"].paper_margin == pytest.approx(-0.1)
    ours = {split: {table3.row_name(t): TABLE3_AUC[t][split] for t in table3.ROWS}
            for split in ("val_seen", "val_unseen")}
    assert all(c.paper_holds and c.ours_holds for c in table3.table3_checks(ours))


def test_check_reports_when_ours_break_the_papers_ordering():
    paper = {"CMA+NVS": 84.0, "CMA": 82.6, "NVS": 63.0}
    ours = {"CMA+NVS": 70.0, "CMA": 75.0, "NVS": 60.0}
    check = check_ordering("x", "val_seen", chain("CMA+NVS", "CMA", "NVS"), paper, ours)
    assert check.paper_holds and not check.ours_holds
    assert check.ours_margin == pytest.approx(-5.0)


def test_as_percent_rejects_out_of_range_auc():
    assert as_percent(0.725, "x") == pytest.approx(72.5)
    for bad in (72.5, -0.1, math.nan):
        with pytest.raises(ValueError, match="row PS"):
            as_percent(bad, "row PS")


# -------------------------------------------------------------------------------- writers


def test_write_table_writes_csv_markdown_and_environment(options):
    check = check_ordering("a > b", "val_seen", [("a", "b")], {"a": 2, "b": 1},
                           {"a": 0.5, "b": 0.75})
    result = TableResult(name="tableX", title="Table X", columns=["row", "auc", "flag"],
                         rows=[{"row": "a", "auc": 71.23456, "flag": True},
                               {"row": "b", "auc": 60.0, "flag": False}],
                         checks=[check], notes=["a note"],
                         runs=[{"label": "cma/PS", "wall_s": 12.0, "reused": True}],
                         wall_s=3.0)
    write_table(result, options)
    with (options.out / "tableX.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["row"] for r in rows] == ["a", "b"]
    assert float(rows[0]["auc"]) == pytest.approx(71.23456), "CSV keeps full precision"
    markdown = (options.out / "tableX.md").read_text()
    assert "| a | 71.2 | yes |" in markdown
    assert "| a > b | val_seen | yes (+1.0) | no (-0.2) |" in markdown
    assert "cma/PS 12 s (cached)" in markdown
    env = json.loads((options.out / "environment.json").read_text())
    for key in ("torch", "device", "git", "seed", "scale", "data_dir", "runs", "table_wall_s"):
        assert key in env
    assert env["runs"][0]["wall_s"] == 12.0 and env["scale"] == "smoke"


# ------------------------------------------------------------------------------ run cache


def test_run_cache_trains_once_per_config_and_reuses_across_instances(tmp_path):
    trainer = FakeTrainer()
    cfg = FakeConfig(data_dir=tmp_path / "w", out_dir=tmp_path / "ignored")
    first = RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "a")
    again = RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "b")
    assert len(trainer.calls) == 1 and not first.reused and again.reused
    assert again.val_auc == first.val_auc and again.checkpoint == first.checkpoint
    assert trainer.calls[0].out_dir == str(tmp_path / "runs" / first.key)
    other = RunCache(tmp_path / "runs", train_fn=trainer).run(
        FakeConfig(data_dir=tmp_path / "w", out_dir=tmp_path / "x", seed=1), "c")
    assert len(trainer.calls) == 2 and not other.reused and other.key != first.key


def test_two_processes_sharing_a_cache_train_a_config_once(tmp_path):
    import threading
    import time

    trainer = FakeTrainer()

    def slow_trainer(cfg):
        time.sleep(0.3)  # long enough for the second cache to ask while the first trains
        return trainer(cfg)

    cfg = FakeConfig(data_dir=tmp_path / "w", out_dir=tmp_path / "ignored")
    records = []
    threads = [threading.Thread(target=lambda: records.append(RunCache(tmp_path / "runs", train_fn=slow_trainer)
                                                              .run(cfg, "a"))) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(trainer.calls) == 1
    assert sorted(r.reused for r in records) == [False, True]


def test_run_cache_key_is_the_run_identity_which_ignores_out_dir():
    base = FakeConfig(data_dir=Path("/d"), out_dir=Path("/o1"))
    assert run_identity(base) == run_identity(FakeConfig(data_dir=Path("/d"), out_dir=Path("/o2"), progress=False))
    assert run_identity(base) != run_identity(FakeConfig(data_dir=Path("/d2"), out_dir=Path("/o1")))
    assert run_identity(base) != run_identity(FakeConfig(data_dir=Path("/d"), out_dir=Path("/o1"),
                                                     negatives=("ps",)))


def test_run_cache_retrains_when_fresh_or_checkpoint_missing(tmp_path):
    trainer = FakeTrainer()
    cfg = FakeConfig(data_dir=tmp_path / "w", out_dir=tmp_path / "o")
    record = RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "a")
    fresh = RunCache(tmp_path / "runs", train_fn=trainer, fresh=True)
    fresh.run(cfg, "a")
    assert fresh.run(cfg, "a").reused, "fresh retrains a key once per session, then reuses"
    record.checkpoint.unlink()
    RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "a")
    assert len(trainer.calls) == 3


def test_table1_and_table3_share_the_all_negatives_cma_run(options):
    trainer = FakeTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    result1 = table1.run(options, cache)
    result3 = table3.run(options, cache)
    assert len(trainer.calls) == 7 + 2, "Table 3's CMA row is Table 1's all-negatives run"
    all_row = next(r for r in result1.rows if r["negatives"] == "PS+PR+RW")
    cma_row = next(r for r in result3.rows if r["training"] == "CMA")
    assert all_row["run_key"] == cma_row["run_key"]
    assert all_row["ours_val_unseen"] == pytest.approx(cma_row["ours_val_unseen"])
    assert cma_row["paper_val_unseen"] == 72.0 and all_row["paper_val_unseen"] == 72.0
    # The fake trainer gives NVS-only the lowest AUC and CMA+NVS the highest.
    assert all(c.ours_holds for c in result3.checks)
    table3.run(options, RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config))
    assert len(trainer.calls) == 9, "a second invocation trains nothing"
    assert (options.out / "table3.csv").is_file() and (options.out / "table1.md").is_file()


# ------------------------------------------------------------------------------- figure 3


def test_diagonality_separates_diagonal_from_constant_and_reversed():
    eye = np.eye(6) + 0.01
    assert diagonality(eye) == pytest.approx(1.0)
    assert diagonality(eye[::-1]) == pytest.approx(-1.0)
    constant = np.zeros((6, 4))
    constant[:, 3] = 1.0
    assert diagonality(constant) == 0.0
    with pytest.raises(ValueError, match="shape"):
        diagonality(np.zeros(5))
    with pytest.raises(ValueError, match="non-finite"):
        diagonality(np.full((3, 3), np.nan))


def test_plot_alignment_writes_a_png_of_the_requested_size(tmp_path):
    import matplotlib.image

    rng = np.random.default_rng(0)
    tokens = ["walk", "past", "the", "bed", "and", "stop", "<EOS>"]
    viewpoints = [f"{i:032x}" for i in range(5)]
    panels = [("(a) all", rng.normal(size=(7, 5)), tokens, viewpoints),
              ("(b) ps", rng.normal(size=(7, 5)), tokens, viewpoints)]
    path = plot_alignment(panels, tmp_path / "fig.png", figsize=(8.0, 4.0), dpi=50)
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (200, 400) and image.shape[2] in (3, 4)
    with pytest.raises(ValueError, match="tokens"):
        plot_alignment([("bad", rng.normal(size=(6, 5)), tokens, viewpoints)],
                       tmp_path / "bad.png")


def fake_alignment(checkpoint: Path, data_dir: Path, split: str, index: int):
    """A diagonal A for the all-negatives fake model, one flat column for PS only."""
    negatives = json.loads((checkpoint.parent / "run.json").read_text())["config"]["negatives"]
    n_tokens, n_steps = 8 + index % 3, 5
    if len(negatives) == 3:
        matrix = np.array([[-abs(t / (n_tokens - 1) - s / (n_steps - 1)) for s in range(n_steps)]
                           for t in range(n_tokens)])
    else:
        matrix = np.tile(np.arange(n_steps, dtype=float), (n_tokens, 1))
    return matrix, [f"w{t}" for t in range(n_tokens)], [f"vp{s:030d}" for s in range(n_steps)]


def test_figure3_writes_png_matrices_and_the_diagonality_comparison(options):
    import matplotlib.image

    from paper_tables import figure3_alignment as figure3

    trainer = FakeTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    table1.run(options, cache)
    result = figure3.run(options, cache, index=1, n_pairs=4, alignment_fn=fake_alignment,
                         count_pairs=lambda data_dir, split: 10)
    assert len(trainer.calls) == 7, "figure 3 reuses Table 1's all-negatives and PS runs"
    rows = {row["model"]: row for row in result.rows}
    assert rows["all"]["diagonality_mean"] > 0.9 and rows["ps"]["diagonality_mean"] == 0.0
    assert result.checks[0].ours_holds
    image = matplotlib.image.imread(result.files["png"])
    width, height = figure3.FIGSIZE
    assert image.shape[:2] == (round(height * figure3.DPI), round(width * figure3.DPI))
    saved = np.load(options.out / "figure3_alignment_all.npy")
    assert saved.shape == (9, 5), "the plotted pair (index 1) has 9 tokens"
    with (options.out / "figure3_alignment_ps.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == 9
    with pytest.raises(IndexError, match="--index 10"):
        figure3.run(options, cache, index=10, alignment_fn=fake_alignment,
                    count_pairs=lambda data_dir, split: 10)


def test_run_cache_names_a_corrupt_record(tmp_path):
    trainer = FakeTrainer()
    cfg = FakeConfig(data_dir=tmp_path / "w", out_dir=tmp_path / "o")
    record = RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "a")
    (tmp_path / "runs" / record.key / "run.json").write_text("{not json")
    with pytest.raises(ValueError, match=f"{record.key}.*run.json"):
        RunCache(tmp_path / "runs", train_fn=trainer).run(cfg, "a")


def test_tables_over_seeds_report_mean_spread_and_per_seed_verdicts(options):
    class SeededTrainer(FakeTrainer):
        """The fake AUCs, shifted by seed: seed 1 swaps the CMA and CMA+NVS order."""

        def __call__(self, cfg):
            result = super().__call__(cfg)
            if cfg.seed == 1 and cfg.tasks == ("cma", "nvs"):
                result.val_auc = {k: v - 0.2 for k, v in result.val_auc.items()}
            return result

    trainer = SeededTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    seeded = dataclasses.replace(options, seeds=(0, 1))
    result = table3.run(dataclasses.replace(seeded, out=options.out / "t3"), cache)
    assert len(trainer.calls) == 6 and {c.seed for c in trainer.calls} == {0, 1}
    rows = {r["training"]: r for r in result.rows}
    both = rows["CMA+NVS"]
    assert both["n_seeds"] == 2
    # fake val_seen AUC 0.85 (seed 0) and 0.65 (seed 1): mean 75, sample sd 14.14
    assert both["ours_val_seen"] == pytest.approx(75.0)
    assert both["ours_val_seen_sd"] == pytest.approx(math.sqrt(200.0))
    assert rows["CMA"]["ours_val_seen_sd"] == 0.0
    assert any("1 of 2 seeds" in note for note in result.notes)


def test_figure3_plots_given_runs_without_training(options):
    from paper_tables import figure3_alignment as figure3

    trainer = FakeTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    seen = []

    def align(checkpoint, data_dir, split, index):
        seen.append(Path(checkpoint).name)
        n_tokens, n_steps = 6, 4
        matrix = np.arange(n_tokens * n_steps, dtype=float).reshape(n_tokens, n_steps) ** 1.5
        return matrix, [f"w{t}" for t in range(n_tokens)], [f"vp{s}" for s in range(n_steps)]

    result = figure3.run(options, cache, n_pairs=3, alignment_fn=align, count_pairs=lambda d, s: 10,
                         path_lengths=lambda d, s: [4, 5, 6, 7], checkpoints={"all": options.out / "long-all",
                                                                              "ps": options.out / "long-ps"})
    assert not trainer.calls, "given runs are plotted, not trained"
    assert {"long-all", "long-ps"} <= set(seen)
    assert "val_unseen[2]" in " ".join(result.notes), "the first pair with a 6-viewpoint path"


def test_table_files_are_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    from paper_tables import common

    target = tmp_path / "table.csv"
    common.write_csv(target, ["a"], [{"a": 1.0}])
    before = target.read_text()

    def killed(*_args):  # the process dies between writing the temporary file and the rename
        raise KeyboardInterrupt

    monkeypatch.setattr(common.os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        common.write_csv(target, ["a"], [{"a": float(i)} for i in range(1000)])
    assert target.read_text() == before


def test_every_pretraining_scale_has_an_agent_speaker_and_augmentation_budget():
    # A scale missing from one stage's map would fail only after its pre-training runs.
    from altr.agents.config import PRESETS as AGENT_PRESETS
    from altr.pretrain import PRESETS as PRETRAIN_PRESETS
    from altr.speaker.config import PRESETS as SPEAKER_PRESETS
    from paper_tables import augmented_data
    from paper_tables import table2_ranked_augmentation as table2
    from paper_tables.agent_runs import AGENT_SCALE

    for scale in PRETRAIN_PRESETS:
        assert AGENT_SCALE[scale] in AGENT_PRESETS
        speaker_scale = augmented_data.SPEAKER_SCALE[scale]
        assert speaker_scale in SPEAKER_PRESETS
        assert augmented_data.AUGMENT_SIZE[speaker_scale] > 0
        assert speaker_scale in table2.AGENT_STEPS
    # The 2.5-hour real scale is a real-data scale of its own, shorter than "real" at every stage.
    assert AGENT_PRESETS["real_quick"]["steps"] < AGENT_PRESETS["real"]["steps"]
    assert SPEAKER_PRESETS["real_quick"]["steps"] < SPEAKER_PRESETS["real"]["steps"]
    assert augmented_data.AUGMENT_SIZE["real_quick"] < augmented_data.AUGMENT_SIZE["real"]
