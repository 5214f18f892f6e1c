"""The shared command line of every run (altr.training.launcher): features by name with the
normalisation the source needs, one rule for the default scale, and the same bad input
getting the same error from every command."""

from __future__ import annotations

import numpy as np
import pytest

from altr.agents.__main__ import main as agents_main
from altr.data import DataDir
from altr.data.features.tsv import write_tsv
from altr.pretrain.__main__ import build_config as pretrain_config_of
from altr.pretrain.__main__ import main as pretrain_main
from altr.reproduce import parse_args as reproduce_args
from altr.speaker.__main__ import main as speaker_main
from altr.training.launcher import default_scale, feature_fields
from paper_tables.agent_runs import agent_config
from paper_tables.run_cache import pretrain_config


def test_features_by_name_choose_their_normalisation(tmp_path):
    assert feature_fields("sight") == {"feature_source": "sight", "feature_path": "", "feature_norm": "global"}
    assert feature_fields("grounded")["feature_norm"] == "global"
    assert feature_fields("objects")["feature_norm"] == "per_dim"
    tsv = tmp_path / "ResNet-152-imagenet.tsv"
    tsv.write_text("")
    assert feature_fields(f"tsv:{tsv}") == {"feature_source": "tsv", "feature_path": str(tsv.resolve()),
                                            "feature_norm": "per_dim"}
    with pytest.raises(ValueError, match="unknown source 'resnet'"):
        feature_fields("resnet")
    with pytest.raises(ValueError, match="tsv needs its file"):
        feature_fields("tsv")
    with pytest.raises(ValueError, match="missing.h5: no such file"):
        feature_fields(f"hdf5:{tmp_path / 'missing.h5'}")
    with pytest.raises(ValueError, match="takes no file"):
        feature_fields("sight:x")


def test_one_default_scale_rule(smoke_data_dir, tmp_path):
    other = tmp_path / "r2r"
    (other / "connectivity").mkdir(parents=True)
    assert default_scale(smoke_data_dir) == default_scale("embedded:smoke") == default_scale(None) == "default"
    assert default_scale(other) == "real_quick"
    assert pretrain_config_of(["--data-dir", str(smoke_data_dir)]).scale == "default"
    assert pretrain_config_of(["--data-dir", str(other)]).scale == "real_quick"
    options, _, _ = reproduce_args(["--data-dir", str(other)])
    assert options.scale == "real_quick"


def _smoke_tsv(data_dir, path, dim=8):
    data = DataDir(data_dir)
    rng = np.random.default_rng(0)
    rows = {(scan, vp): rng.normal(size=(36, dim)).astype(np.float32)
            for scan in data.world.scans for vp in data.world.viewpoints(scan)}
    write_tsv(path, rows)
    return rows


def test_reproduce_passes_a_tsv_to_every_stage_and_it_reaches_the_reader(smoke_data_dir, tmp_path):
    tsv = tmp_path / "features.tsv"
    rows = _smoke_tsv(smoke_data_dir, tsv)
    options, tables, _ = reproduce_args(["--data-dir", str(smoke_data_dir), "--tables", "3", "--scale", "smoke",
                                         "--features", f"tsv:{tsv}", "--out", str(tmp_path / "out")])
    assert tables == ["3"]
    for cfg in (pretrain_config(options, ["cma"], ["pr"]), agent_config(options, "rcm", "none", None, 0)):
        assert (cfg.feature_source, cfg.feature_path, cfg.feature_norm) == ("tsv", str(tsv.resolve()), "per_dim")
    store = DataDir(smoke_data_dir).features(cfg.feature_source, cfg.feature_path)
    (scan, vp), x = next(iter(rows.items()))
    np.testing.assert_array_equal(store.get(scan, vp), x)
    # an ablation's own features still win over --features
    assert pretrain_config(options, ["cma"], ["pr"], feature_source="objects").feature_source == "objects"


@pytest.mark.parametrize("command", [
    lambda argv: pretrain_main(argv),
    lambda argv: agents_main(["train", "--agent", "rcm", *argv]),
    lambda argv: speaker_main(["train", *argv]),
], ids=["pretrain", "agents", "speaker"])
def test_every_command_refuses_the_same_bad_input_the_same_way(command, smoke_data_dir, tmp_path, capsys):
    base = ["--data-dir", str(smoke_data_dir), "--out", str(tmp_path / "run"), "--scale", "smoke"]
    with pytest.raises(SystemExit) as usage:
        command([*base, "--set", "lr"])
    assert usage.value.code == 2 and "--set expects KEY=VALUE, got 'lr'" in capsys.readouterr().err
    assert command([*base, "--set", "no_such_field=1"]) == 2
    err = capsys.readouterr().err
    assert "no_such_field" in err and "Config" in err
    with pytest.raises(SystemExit) as usage:
        command([*base, "--features", "resnet"])
    assert usage.value.code == 2 and "unknown source 'resnet'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        command([*base, "--config", str(tmp_path / "c.json")])  # with --scale: one or the other
    assert "give either --config or --scale" in capsys.readouterr().err
