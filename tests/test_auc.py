"""ROC AUC against the brute-force pairwise definition (ties count one half)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from altr.pretrain.metrics import roc_auc


def _brute_force(scores, labels):
    pos = [s for s, y in zip(scores, labels, strict=True) if y == 1]
    neg = [s for s, y in zip(scores, labels, strict=True) if y == 0]
    wins = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p in pos for n in neg)
    return wins / (len(pos) * len(neg))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(0, 1)), min_size=2, max_size=40))
def test_auc_matches_pairwise_definition_with_ties(items):
    scores = [float(s) for s, _ in items]  # small integer range: many ties
    labels = [y for _, y in items]
    if len(set(labels)) < 2:
        with pytest.raises(ValueError, match="both classes"):
            roc_auc(scores, labels)
        return
    assert roc_auc(scores, labels) == pytest.approx(_brute_force(scores, labels), abs=1e-12)


def test_auc_known_values():
    assert roc_auc([0.9, 0.1], [1, 0]) == 1.0
    assert roc_auc([0.1, 0.9], [1, 0]) == 0.0
    assert roc_auc([0.5, 0.5, 0.5], [1, 0, 0]) == 0.5
    assert roc_auc([3, 1, 2, 0], [1, 1, 0, 0]) == 0.75
    rng = np.random.default_rng(0)
    s = rng.normal(size=2000)
    assert roc_auc(s, rng.integers(0, 2, size=2000)) == pytest.approx(0.5, abs=0.05)


def test_auc_rejects_bad_input():
    with pytest.raises(ValueError, match="NaN"):
        roc_auc([np.nan, 1.0], [1, 0])
    with pytest.raises(ValueError, match="0 or 1"):
        roc_auc([0.0, 1.0], [2, 0])
    with pytest.raises(ValueError, match="labels"):
        roc_auc([0.0, 1.0, 2.0], [1, 0])
