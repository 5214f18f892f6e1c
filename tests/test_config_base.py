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


def test_the_run_identity_follows_the_data_files_a_run_reads(tmp_path):
    import os

    from altr.training.runs import run_identity

    world = tmp_path / "world"
    (world / "connectivity").mkdir(parents=True)
    graph = world / "connectivity" / "s_connectivity.json"
    graph.write_text("[]")
    cfg = AgentConfig.preset("smoke", data_dir=str(world))
    before = run_identity(cfg)
    (world / "README.md").write_text("no input of a run")
    (world / "eval_fixtures").mkdir()
    (world / "eval_fixtures" / "stop.json").write_text("[]")
    assert run_identity(cfg) == before  # files outside the input folders are not read
    graph.write_text("[{}]")
    edited = run_identity(cfg)
    assert edited != before
    (world / "R2R").mkdir()
    (world / "R2R" / "R2R_train.json").write_text("[]")
    added = run_identity(cfg)
    assert added not in (before, edited)
    stat = graph.stat()
    os.utime(graph, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1))  # rewritten with the same bytes
    assert run_identity(cfg) != added


def test_a_run_is_named_by_the_preset_it_equals_not_the_one_it_started_from():
    real = AgentConfig.preset("real", agent="rcm", seed=3)
    relabelled = dataclasses.replace(real, scale="real_quick")
    assert relabelled.nearest_preset() == ("real", {})
    assert dataclasses.replace(real, lr=0.5, gamma=0.0).nearest_preset() == ("real", {"gamma": 0.0, "lr": 0.5})
    # an imitating agent never reads the policy-gradient terms: only the rule differs
    assert dataclasses.replace(real, rcm_rule="imitation").nearest_preset() == ("real", {"rcm_rule": "imitation"})
    pretrain = PretrainConfig.preset("real", n_ps=9)
    assert dataclasses.replace(pretrain, scale="smoke").nearest_preset() == ("real", {"n_ps": 9})


def test_fields_a_run_never_reads_and_the_scale_label_are_no_part_of_its_digest():
    cold = AgentConfig.preset("smoke", agent="rcm", rcm_rule="interleaved")
    assert cold.digest() == dataclasses.replace(cold, il_weight=3.0, sf_teacher_weight=0.0, momentum=0.5,
                                                lr_pretrained=1.0, shrink_lambda=0.9, scale="paper").digest()
    assert cold.digest() != dataclasses.replace(cold, bc_k_decay=0.5).digest()  # the interleaved schedule reads it
    mixed = dataclasses.replace(cold, rcm_rule="mixed")
    assert mixed.digest() == dataclasses.replace(mixed, bc_k_decay=0.5).digest()
    assert mixed.digest() != dataclasses.replace(mixed, il_weight=3.0).digest()
    follower = AgentConfig.preset("smoke", agent="sf")
    assert follower.digest() == dataclasses.replace(follower, gamma=0.5, rcm_rule="mixed").digest()
    assert follower.digest() != dataclasses.replace(follower, sf_teacher_weight=0.0).digest()
    sgd = dataclasses.replace(cold, optimizer="sgd")
    assert sgd.digest() != dataclasses.replace(sgd, momentum=0.5).digest()
