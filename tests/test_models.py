"""Encoders and the two-tower model on synthetic tensors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from altr.models import (
    LanguageEncoder,
    LanguageEncoderConfig,
    TwoTowerConfig,
    TwoTowerModel,
    VisualEncoder,
    VisualEncoderConfig,
    load_encoders,
    save_encoders,
)
from altr.models.losses import info_nce


def _orientations():
    h = np.arange(36) % 12 * np.pi / 6
    e = (np.arange(36) // 12 - 1) * np.pi / 6
    return np.stack([np.sin(h), np.cos(h), np.sin(e), np.cos(e)], 1).astype(np.float32)


def _gen(seed=0):
    return torch.Generator().manual_seed(seed)


LANG = LanguageEncoderConfig(vocab_size=20, embed_dim=8, hidden=6, layers=2, out_dim=10)
VIS = VisualEncoderConfig(feature_dim=5, hidden=12, layers=2, attn_dim=4)


def _model(seed=0):
    return TwoTowerModel(TwoTowerConfig(LANG, VIS, cross_dim=7), _orientations(), generator=_gen(seed))


def test_language_encoder_ignores_padding():
    enc = LanguageEncoder(LANG, generator=_gen())
    sentence = torch.tensor([[3, 4, 5, 2]])
    alone, _ = enc(sentence, torch.tensor([4]))
    batch = torch.tensor([[7, 8, 9, 10, 11, 12, 2], [3, 4, 5, 2, 0, 0, 0]])
    padded, mask = enc(batch, torch.tensor([7, 4]))
    assert torch.allclose(padded[1, :4], alone[0], atol=1e-6)
    assert mask[1].tolist() == [True] * 4 + [False] * 3
    assert torch.all(padded[1, 4:] == 0)


def test_language_encoder_glove_init_and_errors():
    vectors = np.random.default_rng(0).normal(size=(20, 8)).astype(np.float32)
    enc = LanguageEncoder(LANG, generator=_gen(), word_vectors=vectors)
    assert torch.allclose(enc.embedding.weight[5], torch.as_tensor(vectors[5]))
    assert torch.all(enc.embedding.weight[0] == 0)  # <PAD>
    with pytest.raises(ValueError, match="shape"):
        enc.load_word_vectors(vectors[:, :4])
    bad = vectors.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        enc.load_word_vectors(bad)
    with pytest.raises(ValueError, match="lengths"):
        enc(torch.tensor([[3, 2]]), torch.tensor([0]))


def test_visual_encoder_ignores_padding_and_pools_views():
    enc = VisualEncoder(VIS, _orientations(), generator=_gen())
    feats = torch.randn(2, 5, 36, 5, generator=_gen(1))
    mask = torch.tensor([[True] * 5, [True] * 3 + [False] * 2])
    h, v, w = enc(feats, mask)
    h3, v3, _ = enc(feats[1:, :3], mask[1:, :3])
    assert torch.allclose(h[1, :3], h3[0], atol=1e-6) and torch.allclose(v[1, :3], v3[0], atol=1e-6)
    assert torch.all(h[1, 3:] == 0) and torch.all(v[1, 3:] == 0)
    assert torch.allclose(w[0].sum(-1), torch.ones(5))
    assert v.shape == (2, 5, 9)  # D + 4 orientation values
    with pytest.raises(ValueError, match=r"\(36, 5\)"):
        enc(torch.randn(1, 2, 36, 4), torch.ones(1, 2, dtype=torch.bool))


def test_construction_is_seeded_and_leaves_global_rng_alone():
    before = torch.get_rng_state()
    a, b, c = _model(3), _model(3), _model(4)
    assert torch.equal(torch.get_rng_state(), before)
    for (name, pa), (_, pb) in zip(a.named_parameters(), b.named_parameters(), strict=True):
        assert torch.equal(pa, pb), name
    assert not torch.equal(a.visual.query.weight, c.visual.query.weight)


def test_nvs_logits_candidate_masks():
    model = _model()
    P, L = 4, 4
    visual = torch.randn(P, L, VIS.hidden, generator=_gen(2))
    latents = torch.randn(P, L, VIS.view_dim, generator=_gen(3))
    step_mask = torch.tensor([[True] * 4, [True] * 4, [True] * 2 + [False] * 2, [True] * 4])
    candidates = torch.tensor([[0, 1, 2, -1], [3, -1, -1, -1]])
    same_view = torch.zeros(2, 4, L, dtype=torch.bool)
    same_view[0, 1, 2] = True  # negative 1 shares the positive's viewpoint at step 2
    same_view[:, 0] = True  # the positive itself: must stay a candidate
    out = model.nvs_logits(visual, latents, step_mask, candidates, same_view)
    # k=1 gives 2 instructions x 3 query steps, k=2 gives 2 x 2.
    assert out.logits.shape == (10, 4)
    k1 = out.candidate_mask[:6].reshape(2, 3, 4)
    assert k1[0, :, 0].all() and not k1[:, :, 3].any()  # positive always, missing never
    assert k1[0, :, 2].tolist() == [True, False, False]  # negative 2 ends after step 1
    assert k1[0, :, 1].tolist() == [True, False, True]  # target step 2 excluded (same view)
    assert not out.candidate_mask[6:].reshape(2, 2, 4)[1, :, 1:].any()
    expected = torch.einsum("d,de,e->", latents[1, 1], model.nvs_w[0], visual[0, 0])
    assert torch.allclose(out.logits[0, 1], expected, atol=1e-5)
    loss = info_nce(out.logits, out.candidate_mask, out.row_mask)
    assert torch.isfinite(loss)


def test_nvs_path_scores_average_valid_offsets():
    model = _model()
    visual = torch.randn(1, 3, VIS.hidden, generator=_gen(5))
    latents = torch.randn(1, 3, VIS.view_dim, generator=_gen(6))
    got = model.nvs_path_scores(visual, latents, torch.ones(1, 3, dtype=torch.bool))
    terms = [latents[0, t + k] @ model.nvs_w[i] @ visual[0, t] for i, k in enumerate((1, 2)) for t in range(3 - k)]
    assert got.item() == pytest.approx(torch.stack(terms).mean().item(), rel=1e-5)


def test_save_and_load_encoders_round_trip(tmp_path):
    model = _model(9)
    vocab = ["<PAD>", "<UNK>", "<EOS>"] + [f"w{i}" for i in range(17)]
    save_encoders(model.language, model.visual, vocab, tmp_path, seed=9)
    enc = load_encoders(tmp_path)
    assert enc.vocab_tokens == vocab and enc.meta["seed"] == 9
    tokens = torch.tensor([[3, 4, 2]])
    assert torch.equal(enc.language(tokens, torch.tensor([3]))[0], model.language(tokens, torch.tensor([3]))[0])
    feats = torch.randn(1, 2, 36, 5, generator=_gen(1))
    m = torch.ones(1, 2, dtype=torch.bool)
    assert torch.equal(enc.visual(feats, m)[0], model.visual(feats, m)[0])
    (tmp_path / "visual_encoder.pt").unlink()
    with pytest.raises(FileNotFoundError, match="visual_encoder.pt"):
        load_encoders(tmp_path)


def test_feature_normalisation_standardises_inputs_and_travels_with_the_encoder(tmp_path):
    enc = VisualEncoder(VIS, _orientations(), generator=_gen())
    feats = torch.randn(1, 2, 36, 5, generator=_gen(1)) * 3 + 2
    mean, std = np.full(5, 2.0, dtype=np.float32), np.array([3, 3, 3, 3, 0], dtype=np.float32)
    enc.set_feature_normalisation(mean, std)
    views = enc.views(feats)
    assert torch.allclose(views[..., :4], (feats[..., :4] - 2) / 3)
    assert torch.allclose(views[..., 4], feats[..., 4] - 2)  # std 0: only centred
    with pytest.raises(ValueError, match="NaN"):
        enc.set_feature_normalisation(mean, np.full(5, np.nan, dtype=np.float32))
    lang = LanguageEncoder(LANG, generator=_gen())
    save_encoders(lang, enc, ["<PAD>", "<UNK>", "<EOS>"] + [f"w{i}" for i in range(17)], tmp_path)
    loaded = load_encoders(tmp_path).visual
    assert torch.equal(loaded.views(feats), views)


def test_cosine_alignment_is_bounded_by_the_temperature():
    cfg = TwoTowerConfig(LANG, VIS, cross_dim=7, cosine=True, temperature=3.0)
    model = TwoTowerModel(cfg, _orientations(), generator=_gen())
    text = torch.randn(2, 4, LANG.out_dim, generator=_gen(1)) * 10
    visual = torch.randn(3, 5, VIS.hidden, generator=_gen(2)) * 10
    A = model.alignment(text, torch.ones(2, 4, dtype=torch.bool), visual, torch.tensor([0, 0, 1]))
    assert A.shape == (3, 4, 5) and float(A.detach().abs().max()) <= 3.0 + 1e-5
    assert TwoTowerConfig.from_dict(cfg.to_dict()) == cfg
