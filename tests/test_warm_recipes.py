"""Warm-start recipes: the fields each sets from the cold rate, frozen encoders that do not
move (and move once thawed), and the CMA projections carried into the text attention."""

from __future__ import annotations

import math

import pytest
import torch

from altr.agents.config import AgentConfig, recipe_fields
from altr.agents.navigator import attention
from altr.agents.trainer import AgentTask
from altr.pretrain.checkpoint import save_checkpoint
from altr.training import Distributed, weights_digest
from tests.test_agents import fake_encoders, smoke_cfg


def test_recipes_scale_the_cold_rate_and_explicit_fields_win():
    warm = dict(warm_start="both", pretrained="p")
    cold = AgentConfig.preset("real")
    paper = AgentConfig.preset("real", warm_recipe="paper", **warm)
    assert (paper.lr, paper.lr_pretrained) == (cold.lr / 10, cold.lr / 10)
    same = AgentConfig.preset("real", warm_recipe="same-lr", **warm)
    assert (same.lr, same.lr_pretrained) == (cold.lr, cold.lr)
    freeze = AgentConfig.preset("real", warm_recipe="freeze-then-tune", steps=900, **warm)
    assert freeze.frozen_encoder_steps == 300 and freeze.lr_pretrained == cold.lr / 10
    assert AgentConfig.preset("real", warm_recipe="with-projections", **warm).warm_projections
    explicit = AgentConfig.preset("real", warm_recipe="paper", lr_pretrained=3e-5, **warm)
    assert (explicit.lr, explicit.lr_pretrained) == (cold.lr / 10, 3e-5)
    with pytest.raises(ValueError, match="warm_recipe must be one of"):
        recipe_fields("fast", 1e-3, 100)
    with pytest.raises(ValueError, match="recipe for a warm-started agent"):
        AgentConfig.preset("real", warm_recipe="paper")
    with pytest.raises(ValueError, match="needs warm_start='both'"):
        AgentConfig.preset("real", warm_projections=True, warm_start="visual", pretrained="p")


def _digests(task):
    return weights_digest(task.model.language), weights_digest(task.model.visual), weights_digest(task.model.w_c)


@pytest.mark.parametrize("warm", ["both", "none"])
def test_frozen_encoders_stay_put_until_thawed(warm, smoke_data_dir, tmp_path):
    extra = dict(warm_start="both", pretrained=str(tmp_path / "pre")) if warm == "both" else {}
    if warm == "both":
        fake_encoders(smoke_data_dir, tmp_path / "pre")
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", frozen_encoder_steps=2, batch_size=4, val_max_instructions=2,
                    bc_warmup_steps=1, **extra)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    language, visual, head = _digests(task)
    task.train_step()
    task.train_step()
    after = _digests(task)
    assert after[:2] == (language, visual) and after[2] != head  # only the navigator's layers learned
    task.train_step()
    thawed = _digests(task)
    assert thawed[0] != language and thawed[1] != visual


def _fake_cma_run(directory, language, visual, tasks=("cma", "nvs"), cross=12):
    gen = torch.Generator().manual_seed(3)
    model = {"text_proj.weight": torch.randn(cross, language.cfg.out_dim, generator=gen),
             "text_proj.bias": torch.randn(cross, generator=gen),
             "visual_proj.weight": torch.randn(cross, visual.cfg.hidden, generator=gen),
             "visual_proj.bias": torch.randn(cross, generator=gen)}
    save_checkpoint(directory / "checkpoint.pt", {"config": {"tasks": list(tasks)}, "model": model})
    return model


def test_projections_give_the_text_attention_the_alignment_bilinear_form(smoke_data_dir, tmp_path):
    language, visual = fake_encoders(smoke_data_dir, tmp_path / "pre")
    proj = _fake_cma_run(tmp_path / "pre", language, visual)
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start="both", pretrained=str(tmp_path / "pre"),
                    warm_projections=True, val_max_instructions=2)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    gen = torch.Generator().manual_seed(5)
    h = torch.randn(2, visual.cfg.hidden, generator=gen)
    tokens = torch.randn(2, 7, language.cfg.out_dim, generator=gen)
    # The alignment's A_lj between each token and the state, and the navigator's attention weights
    a = torch.einsum("bnc,bc->bn", tokens @ proj["text_proj.weight"].T + proj["text_proj.bias"],
                     h @ proj["visual_proj.weight"].T + proj["visual_proj.bias"])
    _, weights = attention(task.model.text_query(h), tokens)
    assert torch.allclose(weights, torch.softmax(a, dim=1), atol=1e-5)
    assert not torch.allclose(weights, torch.softmax(torch.zeros_like(a), dim=1))
    assert math.isclose(float(task.model.text_query.weight.detach().norm()),
                        float((proj["text_proj.weight"].T @ proj["visual_proj.weight"]).norm())
                        * math.sqrt(language.cfg.out_dim), rel_tol=1e-5)


def test_projections_are_refused_without_a_cma_checkpoint(smoke_data_dir, tmp_path):
    language, visual = fake_encoders(smoke_data_dir, tmp_path / "pre")
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start="both", pretrained=str(tmp_path / "pre"),
                    warm_projections=True)
    with pytest.raises(FileNotFoundError, match="needs the pre-training run directory"):
        AgentTask(cfg, Distributed("cpu")).build(None)
    _fake_cma_run(tmp_path / "pre", language, visual, tasks=("nvs",))
    with pytest.raises(ValueError, match="without CMA"):
        AgentTask(cfg, Distributed("cpu")).build(None)


@pytest.mark.parametrize("rule", ["pretraining", "agent"])
def test_warm_view_dropout_comes_from_the_pretraining_or_the_agent(rule, smoke_data_dir, tmp_path):
    _, visual = fake_encoders(smoke_data_dir, tmp_path / "pre")  # pre-trained without view dropout
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start="both", pretrained=str(tmp_path / "pre"),
                    view_dropout=0.2, warm_view_dropout=rule, val_max_instructions=2)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    assert task.model.visual.cfg.view_dropout == (0.2 if rule == "agent" else visual.cfg.view_dropout)
    assert weights_digest(task.model.visual) == weights_digest(visual)  # the weights transfer either way
    with pytest.raises(ValueError, match="warm_view_dropout='agent' sets a warm-started visual"):
        AgentConfig.preset("real", warm_view_dropout="agent", warm_start="language", pretrained="p")
