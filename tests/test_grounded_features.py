"""Word-grounded object features (altr.data.features.grounded) on tiny fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from altr.data import Vocab
from altr.data.features.grounded import (
    N_STATS,
    WordSpace,
    grounded_view_block,
    name_words,
    principal_projection,
)
from altr.data.features.objects import COMPRESSIONS


def _space():
    vocab = Vocab(["<PAD>", "<UNK>", "<EOS>", "sofa", "bath", "cabinet", "kitchen", "dining", "room"])
    rng = np.random.default_rng(0)
    return WordSpace(vocab, rng.normal(size=(len(vocab), 5)).astype(np.float32)), vocab


def test_name_words_split_on_the_annotation_separators():
    assert name_words("bath#cabinet") == ["bath", "cabinet"]
    assert name_words("familyroom/family room") == ["familyroom", "family", "room"]


def test_view_feature_is_the_area_weighted_sum_of_name_vectors():
    words, vocab = _space()
    g = {t: words.vectors[i] for i, t in enumerate(vocab.tokens)}
    boxes = [("sofa", 3, 0.04), ("sofa", 3, 0.05), ("bath cabinet", 3, 0.16), ("sofa", 7, 0.25),
             ("zeppelin", 3, 0.5)]  # a name with no vocabulary word: statistics only
    room = words.embed("dining room")
    block = grounded_view_block(boxes, room, words, COMPRESSIONS["sqrt"], {})
    assert block.shape == (36, 2 * 5 + N_STATS)
    expected3 = np.sqrt(0.09) * g["sofa"] + np.sqrt(0.16) * (g["bath"] + g["cabinet"]) / 2
    np.testing.assert_allclose(block[3, :5], expected3, atol=1e-12)
    np.testing.assert_allclose(block[7, :5], 0.5 * g["sofa"], atol=1e-12)
    assert not block[0, :5].any()
    # the room part is the same in every view: the mean of its words' vectors
    np.testing.assert_allclose(block[:, 5:10], np.broadcast_to((g["dining"] + g["room"]) / 2, (36, 5)))
    # statistics: log1p(box count) and sqrt(total area), the unnamed box included
    np.testing.assert_allclose(block[3, 10:], [np.log1p(4), np.sqrt(0.75)])
    np.testing.assert_allclose(block[0, 10:], [0.0, 0.0])


def test_viewpoint_without_annotations_has_only_its_room():
    words, _ = _space()
    block = grounded_view_block(None, None, words, COMPRESSIONS["sqrt"], {})
    assert not block.any()


def test_principal_projection_is_orthonormal_and_keeps_the_largest_axes():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 6)) * np.array([10, 5, 1, 0.5, 0.1, 0.01])
    axes = principal_projection(x, 2)
    np.testing.assert_allclose(axes.T @ axes, np.eye(2), atol=1e-10)
    assert abs(axes[0, 0]) > 0.99 and abs(axes[1, 1]) > 0.99


def test_projected_word_space_is_a_linear_map_of_the_vectors():
    words, vocab = _space()
    small = WordSpace(vocab, words.vectors.astype(np.float32), components=3)
    assert small.dim == 3
    # a name's vector is still the mean of its words' (projected) vectors
    both = small.embed("bath cabinet")
    np.testing.assert_allclose(both, (small.embed("bath") + small.embed("cabinet")) / 2, atol=1e-12)


def test_real_grounded_features_cover_the_real_viewpoints(real_data_dir):
    from altr.data import DataDir

    data = DataDir(real_data_dir)
    store = data.features("grounded")
    assert store.dim == 2 * 100 + N_STATS
    assert len(store) == 10_567
    row = store.get(*next(iter(store.keys())))
    assert row.shape == (36, store.dim) and np.isfinite(row).all()
    with pytest.raises(KeyError):
        store.get("no-such-scan", "vp")
