"""NVS targets that do not depend on the query path's state, the per-step view-convention
inputs of the visual encoder, and the pre-training diagnostics (altr.pretrain.diagnostics)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from altr.data.orientation import MOVE_DIM
from altr.models import LanguageEncoderConfig, TwoTowerConfig, TwoTowerModel, VisualEncoderConfig
from altr.pretrain.batches import Group
from altr.pretrain.diagnostics import shuffled_instruction_order
from altr.pretrain.metrics import (
    auc_by_kind,
    constant_predictor_floor,
    interaction_share,
    pooled_auc,
    within_instruction_auc,
)

LANG = LanguageEncoderConfig(vocab_size=20, embed_dim=8, hidden=6, layers=1, out_dim=10)
VIS = VisualEncoderConfig(feature_dim=5, hidden=12, layers=2, attn_dim=4, move_dim=MOVE_DIM)


def _model(target: str) -> TwoTowerModel:
    orientations = np.zeros((36, 4), dtype=np.float32)
    return TwoTowerModel(TwoTowerConfig(LANG, VIS, cross_dim=7, nvs_target=target), orientations,
                         generator=torch.Generator().manual_seed(0))


def _inputs(seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    features = torch.randn(3, 4, 36, 5, generator=g)
    orientations = torch.randn(3, 4, 36, 4, generator=g)
    moves = torch.randn(3, 4, MOVE_DIM, generator=g)
    return features, torch.ones(3, 4, dtype=torch.bool), orientations, moves


def _targets(model: TwoTowerModel, features, step_mask, orientations, moves) -> torch.Tensor:
    views = model.visual.views(features, orientations)
    _, pooled, _ = model.visual.encode_views(views, step_mask, moves)
    return model.nvs_targets(views, pooled)


@pytest.mark.parametrize("target, independent", [("learned", True), ("state", False)])
def test_nvs_target_does_not_change_with_the_query_state(target, independent):
    model = _model(target).eval()
    inputs = _inputs()
    before = _targets(model, *inputs)
    with torch.no_grad():  # another query state: other recurrent weights, other move inputs
        for cell in model.visual.cells:
            cell.weight_hh.mul_(-3.0)
        model.visual.query.weight.add_(1.0)
    features, mask, orientations, moves = inputs
    after = _targets(model, features, mask, orientations, moves * 5)
    # the context-free target is unchanged; the encoder's own pooling (the ablation) is not
    assert torch.allclose(before, after) == independent


def test_visual_encoder_reads_per_step_orientations_and_moves():
    model = _model("learned").eval()
    features, mask, orientations, moves = _inputs()
    h1, _, _ = model.visual(features, mask, orientations, moves)
    h2, _, _ = model.visual(features, mask, orientations.flip(2), moves)
    h3, _, _ = model.visual(features, mask, orientations, moves.flip(2))
    assert not torch.allclose(h1, h2) and not torch.allclose(h1, h3)
    with pytest.raises(ValueError, match="move inputs"):
        model.visual(features, mask, orientations, None)


def test_view_dropout_only_acts_in_training():
    model = TwoTowerModel(TwoTowerConfig(LANG, replace(VIS, view_dropout=0.5), cross_dim=7),
                          np.zeros((36, 4), dtype=np.float32), generator=torch.Generator().manual_seed(0))
    features, _, orientations, _ = _inputs()
    model.eval()
    assert torch.equal(model.visual.views(features, orientations), model.visual.views(features, orientations))
    model.train()
    dropped = model.visual.views(features, orientations)
    assert (dropped[..., :5] == 0).float().mean() > 0.3
    assert torch.equal(dropped[..., 5:], orientations)  # orientations are never dropped


def test_balanced_floor_is_the_closed_form():
    for n in (1, 4, 10):
        assert constant_predictor_floor(1, n, pos_weight=n) == pytest.approx(2 * n * math.log(2) / (n + 1))
    # unweighted: the entropy of the label prior
    p = 1 / 11
    assert constant_predictor_floor(1, 10) == pytest.approx(-(p * math.log(p) + (1 - p) * math.log(1 - p)))


def test_interaction_share_separates_additive_from_token_specific_alignment():
    tokens, steps = np.arange(6.0)[:, None], np.arange(5.0)[None, :]
    assert interaction_share(3 * tokens + 2 * steps) == pytest.approx(0.0, abs=1e-12)
    diagonal = -np.abs(tokens * 4 / 5 - steps)  # each token prefers its own step
    assert interaction_share(diagonal) > 0.3
    assert math.isnan(interaction_share(np.ones((3, 3))))


def test_within_instruction_auc_and_per_kind_auc():
    # two instructions: [pos, pr, rw] and [pos, pr, ps]
    scores = np.array([2.0, 1.0, 3.0, 0.5, 0.0, 0.5])
    labels = np.array([1, 0, 0, 1, 0, 0])
    kinds = ["pos", "pr", "rw", "pos", "pr", "ps"]
    # instruction 1: beats pr, loses to rw -> 0.5; instruction 2: beats pr -> 1.0
    assert within_instruction_auc(scores, labels, kinds, [3, 3], ("pr", "rw")) == pytest.approx(0.75)
    by_kind = auc_by_kind(scores, labels, kinds)
    # pooled over instructions: both positives (2.0, 0.5) against each kind's negatives
    assert by_kind["pr"] == 0.75 and by_kind["rw"] == 0.0 and by_kind["ps"] == pytest.approx(0.75)
    # pooled PR+RW leaves the PS pair out: 3 of the 6 (positive, negative) pairs are won
    assert pooled_auc(scores, labels, kinds, ("pr", "rw")) == pytest.approx(3 / 6)


def test_shuffled_order_never_reads_an_instruction_of_the_same_path():
    paths = [("a", "b"), ("a", "b"), ("a", "b"), ("c", "d"), ("e", "f"), ("c", "d")]
    groups = [Group(key=str(i), scan="s", token_ids=(i,), paths=(p,), kinds=("pos",)) for i, p in enumerate(paths)]
    for seed in range(20):
        order = shuffled_instruction_order(groups, seed)
        assert sorted(order) == list(range(len(groups)))
        assert all(groups[order[i]].paths[0] != groups[i].paths[0] for i in range(len(groups)))
