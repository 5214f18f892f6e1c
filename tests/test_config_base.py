"""The config base every run shares (altr.training.config): one unknown-key error, JSON
round trips, presets, and a digest that ignores what does not change the result."""

from __future__ import annotations

import dataclasses
import json

import pytest

from altr.agents.config import AgentConfig
from altr.pretrain.config import PretrainConfig
from altr.speaker.config import SpeakerConfig

CONFIGS = [PretrainConfig, AgentConfig, SpeakerConfig]


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_config_shares_presets_errors_and_json(cls, tmp_path):
    cfg = cls.preset("smoke")
    assert cfg.scale == "smoke" and cls.from_dict(cfg.to_dict()) == cfg
    path = tmp_path / "c.json"
    path.write_text(json.dumps(cfg.to_dict()))
    assert cls.from_json(path) == cfg
    with pytest.raises(ValueError, match=rf"^{cls.__name__}: unknown key\(s\) \['nope'\]"):
        cls.preset("smoke", nope=1)
    with pytest.raises(ValueError, match=rf"{cls.__name__}: unknown scale 'huge'"):
        cls.preset("huge")
    path.write_text('{"nope": 1}')
    with pytest.raises(ValueError, match=rf"c.json: {cls.__name__}: unknown key"):
        cls.from_json(path)


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_the_digest_follows_the_result_not_the_bookkeeping(cls):
    cfg = cls.preset("smoke")
    assert cfg.digest() == cls.preset("smoke", out_dir="elsewhere", progress=False).digest()
    assert cfg.digest() != cls.preset("smoke", seed=cfg.seed + 1).digest()


def test_fields_added_after_a_release_leave_its_digest_alone():
    cfg = AgentConfig.preset("smoke")
    old = {k: v for k, v in cfg.semantic_dict().items()}
    assert not set(AgentConfig.DIGEST_ONLY_WHEN_SET) & set(old)  # at their defaults: not in the digest
    frozen = dataclasses.replace(cfg, frozen_encoder_steps=5)
    assert frozen.semantic_dict()["frozen_encoder_steps"] == 5 and frozen.digest() != cfg.digest()


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_the_run_identity_is_the_digests_fields_and_the_inputs_they_name_by_place(cls, tmp_path):
    from altr.training.runs import identity_fields, run_identity

    cfg = cls.preset("smoke", data_dir=str(tmp_path / "cache" / "world"))
    fields = identity_fields(cfg, tmp_path / "cache")
    assert fields.pop("data_dir") == "cache:world"
    assert fields == json.loads(json.dumps(cfg.semantic_dict()))  # one field list: the config's
    assert run_identity(cfg) == run_identity(cls.preset("smoke", data_dir=cfg.data_dir, out_dir="x", progress=False))
    moved = cls.preset("smoke", data_dir=str(tmp_path / "other"))
    assert moved.digest() == cfg.digest() and run_identity(moved) != run_identity(cfg)  # another world, another run
    assert run_identity(cls.preset("smoke", data_dir=cfg.data_dir, seed=1)) != run_identity(cfg)
    with pytest.raises(TypeError, match="expected a RunConfig"):
        run_identity({"seed": 0})
