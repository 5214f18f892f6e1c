"""PretrainConfig: presets, validation, unknown keys, JSON round trip, CLI parsing."""

from __future__ import annotations

import json

import pytest

from altr.pretrain import PRESETS, PretrainConfig
from altr.pretrain.__main__ import build_config


def test_presets_and_paper_sizes():
    paper = PretrainConfig.preset("paper")
    assert (paper.embed_dim, paper.text_hidden, paper.text_layers) == (300, 256, 2)
    assert (paper.visual_hidden, paper.visual_layers, paper.cross_dim, paper.attn_dim) == (512, 2, 128, 128)
    assert (paper.lr, paper.momentum, paper.lr_decay, paper.decay_every()) == (1e-2, 0.9, 0.8, 500_000)
    assert paper.negative_counts() == {"ps": 4, "rw": 3, "pr": 3} and paper.alpha == 0.5
    assert paper.optimizer == "sgd" and not paper.cosine and not paper.balance_classes
    smoke = PretrainConfig.preset("smoke", steps=90)
    assert smoke.decay_every() == 30 and smoke.scale == "smoke"
    assert set(PRESETS) == {"smoke", "default", "real", "real_quick", "paper"}
    # the real-data scale: at least 5 epochs of the 14,039 R2R train instructions
    real = PretrainConfig.preset("real")
    assert real.steps * real.batch_instructions >= 5 * 14_039
    assert (real.feature_source, real.feature_norm) == ("sight", "global")
    # one view convention everywhere
    for scale in PRESETS:
        cfg = PretrainConfig.preset(scale)
        assert (cfg.view_frame, cfg.move_input, cfg.nvs_target) == ("arrival", "previous", "learned")


def test_view_convention_options_are_validated():
    with pytest.raises(ValueError, match="view_frame"):
        PretrainConfig(view_frame="house")
    with pytest.raises(ValueError, match="move_input"):
        PretrainConfig(move_input="sideways")
    with pytest.raises(ValueError, match="nvs_target"):
        PretrainConfig(nvs_target="query")
    with pytest.raises(ValueError, match="view_dropout"):
        PretrainConfig(view_dropout=1.0)
    # configs written before feature_norm had modes still load
    assert PretrainConfig(feature_norm=True).feature_norm == "per_dim"
    assert PretrainConfig(feature_norm=False).feature_norm == "none"


def test_unknown_keys_and_bad_values_are_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown key"):
        PretrainConfig.from_dict({"stepz": 3})
    with pytest.raises(ValueError, match="tasks"):
        PretrainConfig(tasks=("cma", "xyz"))
    with pytest.raises(ValueError, match="negatives"):
        PretrainConfig(negatives=())
    with pytest.raises(ValueError, match="lr"):
        PretrainConfig(lr=float("nan"))
    with pytest.raises(ValueError, match="score 'nvs'"):
        PretrainConfig(tasks=("cma",), score="nvs")
    with pytest.raises(ValueError, match="multiple of log_every"):
        PretrainConfig(checkpoint_every=15, log_every=10)
    path = tmp_path / "c.json"
    path.write_text("{not json")
    with pytest.raises(ValueError, match="c.json"):
        PretrainConfig.from_json(path)


def test_negative_subsets_and_score_kind():
    cfg = PretrainConfig(negatives="ps,rw", tasks="nvs")
    assert cfg.negatives == ("ps", "rw") and cfg.negative_counts() == {"ps": 4, "rw": 3, "pr": 0}
    assert cfg.score_kind() == "nvs"
    assert PretrainConfig(tasks=("cma", "nvs")).score_kind() == "cma"


def test_json_round_trip_and_cli(tmp_path, smoke_data_dir):
    cfg = PretrainConfig.preset("smoke", data_dir="/d", out_dir="/o", tasks=("nvs",))
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps(cfg.to_dict()))
    assert PretrainConfig.from_json(path) == cfg
    cli = build_config(["--scale", "smoke", "--tasks", "cma", "--negatives", "pr,ps", "--data-dir", str(smoke_data_dir),
                        "--out", "/o", "--steps", "7", "--set", "lr=0.5", "--set", "log_every=7",
                        "--set", "checkpoint_every=7"])
    assert (cli.tasks, cli.negatives, cli.steps, cli.lr, cli.text_hidden) == (("cma",), ("ps", "pr"), 7, 0.5, 64)
    assert build_config(["--config", str(path), "--steps", "20"]).steps == 20
