"""The pre-training loop on a generated smoke world: it learns, it resumes bit-for-bit, its
checkpoints and encoders are usable, and every variant trains."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from support.pinned import assert_pinned

from altr.models import load_encoders
from altr.pretrain import (
    PretrainConfig,
    TrainingStopped,
    alignment_matrix,
    evaluate_checkpoint,
    load_pretrained,
    score_pairs,
    train,
)
from altr.pretrain.checkpoint import read_checkpoint
from altr.training import weights_digest


def _tiny(data_dir, out_dir, **overrides):
    """A few-step configuration for tests of the loop's mechanics (not of learning)."""
    base = dict(data_dir=str(data_dir), out_dir=str(out_dir), steps=8, batch_instructions=4,
                checkpoint_every=3, log_every=1, val_max_instructions=12, progress=False,
                text_hidden=8, text_out=8, visual_hidden=8, attn_dim=8, cross_dim=8)
    return PretrainConfig.preset("smoke", **{**base, **overrides})


@pytest.fixture(scope="module")
def smoke_run(smoke_data_dir, tmp_path_factory):
    cfg = PretrainConfig.preset("smoke", data_dir=str(smoke_data_dir), out_dir=str(tmp_path_factory.mktemp("run")),
                                progress=False)
    return train(cfg)


def test_the_smoke_run_trains_as_pinned(smoke_run):
    assert_pinned("pretrain", smoke_run.out_dir)


def test_smoke_preset_learns_to_align(smoke_run, smoke_data_dir):
    # The easy split: train positives against path substitutions (PS, the easiest kind).
    easy = evaluate_checkpoint(smoke_run.checkpoint, smoke_data_dir, "train", negatives=("ps",), max_instructions=120)
    assert easy > 0.9, easy
    # The paper's protocol (PR + RW) on held-out pairs: above chance after the smoke preset's 200 steps.
    assert smoke_run.val_auc["val_seen"] > 0.55 and smoke_run.val_auc["val_unseen"] > 0.55, smoke_run.val_auc
    first, last = smoke_run.history[0], smoke_run.history[-1]
    assert last["loss"] < first["loss"]
    for key in ("step", "loss", "loss_cma", "loss_nvs", "pairs_per_s", "data_s", "model_s", "lr"):
        assert key in last
    assert last["step"] == smoke_run.config.steps and last["pairs_per_s"] > 0
    assert smoke_run.wall_s > 0 and smoke_run.score_kind == "cma"
    summary = json.loads((smoke_run.out_dir / "result.json").read_text())
    assert summary["val_auc"] == smoke_run.val_auc


def test_checkpoint_records_provenance_and_reproduces_val_auc(smoke_run, smoke_data_dir):
    state = read_checkpoint(smoke_run.checkpoint)
    assert state["seed"] == 0 and state["git_revision"] and state["finished"]
    assert PretrainConfig.from_dict(state["config"]) == smoke_run.config
    auc = evaluate_checkpoint(smoke_run.checkpoint, smoke_data_dir, "val_seen",
                              seed=smoke_run.config.val_seed, max_instructions=smoke_run.config.val_max_instructions)
    assert auc == pytest.approx(smoke_run.val_auc["val_seen"], abs=1e-9)


def test_saved_encoders_match_the_trained_model(smoke_run):
    enc = load_encoders(smoke_run.encoders_dir)
    model = load_pretrained(smoke_run.checkpoint).model
    for name, value in model.language.state_dict().items():
        assert torch.equal(enc.language.state_dict()[name], value), name
    for name, value in model.visual.state_dict().items():
        assert torch.equal(enc.visual.state_dict()[name], value), name
    assert enc.vocab_tokens[:3] == ["<PAD>", "<UNK>", "<EOS>"] and enc.meta["feature_source"] == "objects"


def test_alignment_matrix_and_pair_scores(smoke_run, smoke_data_dir):
    from altr.data import DataDir

    A, tokens, viewpoints = alignment_matrix(smoke_run, smoke_data_dir, "val_seen", 0)
    ins = DataDir(smoke_data_dir).instructions("val_seen")[0]
    assert A.shape == (len(tokens), len(viewpoints)) and tokens[-1] == "<EOS>"
    assert viewpoints == list(ins.path) and np.isfinite(A).all()
    scores = score_pairs(smoke_run.checkpoint, smoke_data_dir, [(ins.scan, ins.path, ins.text),
                                                                 (ins.scan, ins.path[::-1], ins.text)])
    assert scores.shape == (2,) and np.isfinite(scores).all()
    with pytest.raises(IndexError, match="outside"):
        alignment_matrix(smoke_run, smoke_data_dir, "val_seen", 10**6)


def _final_state(result):
    return read_checkpoint(result.checkpoint)["model"]


def test_resume_after_interruption_is_bit_exact(smoke_data_dir, tmp_path):
    whole = train(_tiny(smoke_data_dir, tmp_path / "whole"))
    with pytest.raises(TrainingStopped):
        train(_tiny(smoke_data_dir, tmp_path / "cut"), stop_at_step=5)  # last checkpoint: step 3
    assert read_checkpoint(tmp_path / "cut")["step"] == 3
    resumed = train(_tiny(smoke_data_dir, tmp_path / "cut"))
    a, b = _final_state(whole), _final_state(resumed)
    assert a.keys() == b.keys()
    for name in a:
        assert torch.equal(a[name], b[name]), name
    assert [h["loss"] for h in whole.history] == [h["loss"] for h in resumed.history]
    assert whole.val_auc == resumed.val_auc
    # a finished run is returned as is; a changed config is refused
    again = train(_tiny(smoke_data_dir, tmp_path / "cut"))
    assert again.val_auc == resumed.val_auc and again.history == resumed.history
    with pytest.raises(ValueError, match="lr"):
        train(_tiny(smoke_data_dir, tmp_path / "cut", lr=0.3))


def test_same_seed_same_curve_other_seed_other_curve(smoke_data_dir, tmp_path):
    a = train(_tiny(smoke_data_dir, tmp_path / "a", steps=3, checkpoint_every=3))
    b = train(_tiny(smoke_data_dir, tmp_path / "b", steps=3, checkpoint_every=3))
    c = train(_tiny(smoke_data_dir, tmp_path / "c", steps=3, checkpoint_every=3, seed=1))
    assert [h["loss"] for h in a.history] == [h["loss"] for h in b.history]
    assert [h["loss"] for h in a.history] != [h["loss"] for h in c.history]


@pytest.mark.parametrize(("tasks", "negatives", "kind"), [(("nvs",), ("pr",), "nvs"), (("cma",), ("ps", "rw"), "cma")])
def test_variants_train_and_score(smoke_data_dir, tmp_path, tasks, negatives, kind):
    result = train(_tiny(smoke_data_dir, tmp_path, tasks=tasks, negatives=negatives, steps=3, checkpoint_every=3))
    assert result.score_kind == kind
    assert set(result.val_auc) == {"val_seen", "val_unseen"}
    assert all(0.0 <= v <= 1.0 for v in result.val_auc.values())
    entry = result.history[-1]
    assert ("loss_nvs" in entry) == ("nvs" in tasks) and ("loss_cma" in entry) == ("cma" in tasks)


def test_bad_inputs_are_clear_errors(smoke_data_dir, tmp_path):
    with pytest.raises(ValueError, match="out_dir"):
        train(PretrainConfig.preset("smoke", data_dir=str(smoke_data_dir)))
    with pytest.raises(FileNotFoundError, match="nowhere"):
        train(_tiny(tmp_path / "nowhere", tmp_path / "o"))
    with pytest.raises(FileNotFoundError, match="checkpoint"):
        evaluate_checkpoint(tmp_path / "missing.pt", smoke_data_dir, "val_seen")


def test_a_release_warm_starts_an_agent_with_its_projections(smoke_run, smoke_data_dir, tmp_path, capsys):
    from altr.agents.config import AgentConfig
    from altr.agents.trainer import AgentTask
    from altr.pretrain.release import main as release_main
    from altr.training import Distributed

    out = tmp_path / "release"
    assert release_main([str(smoke_run.out_dir), "--out", str(out), "--trained-by", "python -m altr.pretrain ..."]) == 0
    record = json.loads((out / "release.json").read_text())
    assert record["command"] == "python -m altr.pretrain ..." and record["val_auc"] == smoke_run.val_auc
    assert record["config"]["data_dir"] == "" and "optimizer" not in torch.load(out / "checkpoint.pt")
    assert record["machine"]["cpu_count"] == json.loads((smoke_run.out_dir / "environment.json").read_text())["cpu_count"]
    assert weights_digest(load_pretrained(out).model) == weights_digest(load_pretrained(smoke_run.out_dir).model)
    from altr.agents.release import write_index

    index = write_index(out.parent).read_text()  # listed apart from agent releases, with its AUC
    assert f"| [release](release/) | cma+nvs | {100 * smoke_run.val_auc['val_seen']:.1f} |" in index
    cfg = AgentConfig.preset("smoke", data_dir=str(smoke_data_dir), out_dir=str(tmp_path / "agent"), progress=False,
                             warm_start="both", pretrained=str(out), warm_recipe="with-projections",
                             move_input=smoke_run.config.move_input, feature_source=smoke_run.config.feature_source)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    assert weights_digest(task.model.language) == weights_digest(load_pretrained(out).model.language)
    assert release_main([str(tmp_path / "nothing"), "--out", str(out), "--trained-by", "x"]) == 2
    assert "not a finished pre-training run" in capsys.readouterr().err


def test_committed_pretraining_releases_load_with_their_weights_digest():
    from pathlib import Path

    from altr.training.checkpoint import state_digest

    released = sorted(p.parent for p in (Path(__file__).parent.parent / "docs" / "results").glob("*/pretrain-*/release.json"))
    assert released, "the real-scale CMA+NVS pre-training is released under docs/results/"
    for release in released:
        record = json.loads((release / "release.json").read_text())
        assert record["command"].startswith("python -m altr.pretrain ") and record["val_auc"], release
        if (release / "checkpoint.pt").is_file():
            assert state_digest(load_pretrained(release).model.state_dict()) == record["weights_digest"], release
            assert load_encoders(release / "encoders").meta["move_input"] == record["config"]["move_input"]
