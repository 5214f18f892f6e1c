"""DataDir over a generated world, the cached embedded world, and the command line."""

from __future__ import annotations

import numpy as np
import pytest

import altr.data.generate as generate
from altr.data import DataDir, embedded_data_dir
from altr.data.__main__ import main
from altr.data.check import check_data_dir


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ALTR_CACHE", str(tmp_path / "cache"))


def test_embedded_world_is_generated_once(tmp_path, monkeypatch):
    root = embedded_data_dir("smoke", seed=0)
    name = f"smoke-seed0-{generate.generator_fingerprint()}"
    assert root == tmp_path / "cache" / "worlds" / name
    assert [p.name for p in root.parent.iterdir()] == [name]  # no temp folder left
    dd = DataDir(root)
    assert dd.split("train") and dd.world.scans
    assert dd.split("train")[0].scan in dd.world.scans

    def fail(*args, **kwargs):
        raise AssertionError("generated a second time")

    monkeypatch.setattr(generate, "generate_world", fail)
    assert embedded_data_dir("smoke", seed=0) == root
    with pytest.raises(ValueError, match="size must be one of"):
        embedded_data_dir("huge")


def test_datadir_on_generated_world(tmp_path):
    root = generate.generate_world(tmp_path / "world", "smoke", 1)
    dd = DataDir(root)
    vocab = dd.vocab()
    vectors, missing = dd.word_vectors(vocab)
    assert vectors.shape == (len(vocab), 300) and missing == 0
    store = dd.features("objects", workers=1)
    record = dd.split("val_unseen")[0]
    assert store.get_many(record.scan, record.path).shape == (len(record.path), 36, store.dim)
    aug = dd.split("aug")
    assert all(r.quality is not None and 0 <= r.quality <= 1 for r in aug)
    assert all(v < len(vocab) for v in vocab.encode(dd.instructions("train")[0].text))


def test_cli_generate_then_features(tmp_path, capsys):
    out = tmp_path / "cli-world"
    assert main(["generate", str(out), "--size", "smoke", "--seed", "2"]) == 0
    assert check_data_dir(out).ok
    assert main(["features", str(out), "--source", "objects", "--workers", "1"]) == 0
    assert "MemmapFeatureStore('objects'" in capsys.readouterr().out
    assert main(["features", str(out), "--source", "tsv"]) == 2
    assert main(["features", str(out), "--source", "tsv", str(tmp_path / "none.tsv")]) == 1
    assert "none.tsv: TSV feature file not found" in capsys.readouterr().err


def test_missing_data_directory(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere: data directory not found"):
        DataDir(tmp_path / "nowhere")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match="connectivity graphs not found"):
        _ = DataDir(empty).world
    assert not check_data_dir(empty).ok


def test_object_features_are_deterministic_across_builds(tmp_path):
    root = generate.generate_world(tmp_path / "w", "smoke", 3)
    first = np.asarray(DataDir(root).features("objects", workers=2).array).copy()
    from altr.data.features.objects import ObjectFeatureConfig, build_object_features

    again = build_object_features(
        DataDir(root), ObjectFeatureConfig(), tmp_path / "again", workers=1
    )
    np.testing.assert_array_equal(first, np.asarray(again.array))
