"""Pure alignment score (Eqs. 7-9) and losses (BCE, InfoNCE, combined)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from hypothesis import given, settings
from hypothesis import strategies as st

from altr.models.alignment import alignment_matrix, cma_score
from altr.models.losses import alignment_loss, combined_loss, info_nce

FAST = settings(max_examples=40, deadline=None)


def _random(shape, seed):
    return torch.randn(*shape, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)


def _reference_score(A: np.ndarray) -> float:
    """Eqs. 8-9 written out literally for one unpadded matrix."""
    c = []
    for row in A:
        w = np.exp(row - row.max())
        w /= w.sum()
        c.append(float((w * row).sum()))
    c = np.array(c)
    w = np.exp(-(c - c.min()))
    w /= w.sum()
    return float((w * c).sum())


dims = st.tuples(st.integers(1, 6), st.integers(1, 5), st.integers(0, 10_000))


@FAST
@given(dims)
def test_cma_score_matches_literal_equations(d):
    n, m, seed = d
    A = _random((1, n, m), seed) * 3
    got = cma_score(A, torch.ones(1, n, dtype=torch.bool), torch.ones(1, m, dtype=torch.bool))
    assert got.item() == pytest.approx(_reference_score(A[0].numpy()), rel=1e-9, abs=1e-9)


@FAST
@given(dims, st.integers(0, 4), st.integers(0, 4))
def test_cma_score_invariant_to_padding_values(d, pad_n, pad_m):
    """Padded rows/columns, whatever they contain, do not change the score."""
    n, m, seed = d
    A = _random((1, n, m), seed)
    base = cma_score(A, torch.ones(1, n, dtype=torch.bool), torch.ones(1, m, dtype=torch.bool))
    big = _random((1, n + pad_n, m + pad_m), seed + 1) * 100
    big[:, :n, :m] = A
    tmask = torch.arange(n + pad_n)[None] < n
    smask = torch.arange(m + pad_m)[None] < m
    assert cma_score(big, tmask, smask).item() == pytest.approx(base.item(), rel=1e-12, abs=1e-12)


@FAST
@given(dims)
def test_cma_score_invariant_to_permuting_tokens_and_steps(d):
    """Eq. 8 pools over steps and Eq. 9 over tokens: both are symmetric pools, so permuting the
    rows or the columns of A leaves the score unchanged (order enters only through H^X, H^V)."""
    n, m, seed = d
    A = _random((1, n, m), seed)
    g = torch.Generator().manual_seed(seed)
    rows, cols = torch.randperm(n, generator=g), torch.randperm(m, generator=g)
    ones_n, ones_m = torch.ones(1, n, dtype=torch.bool), torch.ones(1, m, dtype=torch.bool)
    assert cma_score(A[:, rows][:, :, cols], ones_n, ones_m).item() == pytest.approx(
        cma_score(A, ones_n, ones_m).item(), rel=1e-12, abs=1e-12
    )


def test_cma_score_is_a_soft_worst_case():
    """One unaligned token drags the score towards its (low) value: a soft minimum."""
    good = torch.full((1, 4, 3), 5.0, dtype=torch.float64)
    bad = good.clone()
    bad[0, 2] = -5.0
    ones = torch.ones(1, 4, dtype=torch.bool), torch.ones(1, 3, dtype=torch.bool)
    assert cma_score(good, *ones).item() == pytest.approx(5.0)
    assert cma_score(bad, *ones).item() < -4.9


def test_cma_score_rejects_empty_masks_and_bad_shapes():
    A = torch.zeros(2, 3, 4)
    with pytest.raises(ValueError, match="no valid path steps"):
        cma_score(A, torch.ones(2, 3, dtype=torch.bool), torch.tensor([[True] * 4, [False] * 4]))
    with pytest.raises(ValueError, match="no valid tokens"):
        cma_score(A, torch.zeros(2, 3, dtype=torch.bool), torch.ones(2, 4, dtype=torch.bool))
    with pytest.raises(ValueError, match="step_mask"):
        cma_score(A, torch.ones(2, 3, dtype=torch.bool), torch.ones(2, 5, dtype=torch.bool))
    with pytest.raises(ValueError, match="sizes differ"):
        alignment_matrix(torch.zeros(2, 3, 8), torch.zeros(2, 4, 7))


def test_alignment_matrix_is_batched_dot_product():
    x, v = _random((2, 3, 5), 0), _random((2, 4, 5), 1)
    A = alignment_matrix(x, v)
    assert torch.allclose(A[1, 2, 3], (x[1, 2] * v[1, 3]).sum())


@FAST
@given(st.integers(1, 20), st.integers(0, 10_000))
def test_alignment_loss_matches_torch_reference(p, seed):
    logits = _random((p,), seed) * 4
    labels = (_random((p,), seed + 1) > 0).double()
    expected = -(labels * torch.log(torch.sigmoid(logits)) + (1 - labels) * torch.log(1 - torch.sigmoid(logits))).mean()
    assert alignment_loss(logits, labels).item() == pytest.approx(expected.item(), rel=1e-9)


@FAST
@given(st.integers(1, 8), st.integers(1, 6), st.integers(0, 10_000))
def test_info_nce_is_cross_entropy_of_the_positive(r, c, seed):
    logits = _random((r, c), seed)
    mask = torch.ones(r, c, dtype=torch.bool)
    expected = F.cross_entropy(logits, torch.zeros(r, dtype=torch.long))
    assert info_nce(logits, mask).item() == pytest.approx(expected.item(), rel=1e-9)


@FAST
@given(st.integers(1, 8), st.integers(2, 6), st.integers(0, 10_000))
def test_info_nce_masked_entries_do_not_matter(r, c, seed):
    logits = _random((r, c), seed)
    g = torch.Generator().manual_seed(seed)
    mask = torch.rand(r, c, generator=g) > 0.4
    mask[:, 0] = True
    rows = torch.rand(r, generator=g) > 0.3
    rows[0] = True
    changed = logits.clone()
    changed[~mask] = _random((int((~mask).sum()),), seed + 7) * 1e3
    changed[~rows] = 1e6
    got = info_nce(changed, mask, rows)
    ref = torch.stack([F.cross_entropy(logits[i, mask[i]][None], torch.zeros(1, dtype=torch.long)) for i in range(r) if rows[i]]).mean()
    assert got.item() == pytest.approx(ref.item(), rel=1e-9)


def test_info_nce_errors():
    with pytest.raises(ValueError, match="positive"):
        info_nce(torch.zeros(2, 3), torch.tensor([[True, True, True], [False, True, True]]))
    with pytest.raises(ValueError, match="no row"):
        info_nce(torch.zeros(2, 3), torch.ones(2, 3, dtype=torch.bool), torch.zeros(2, dtype=torch.bool))


def test_combined_loss_weights():
    a, b = torch.tensor(2.0), torch.tensor(4.0)
    assert combined_loss(a, b, 0.5).item() == 3.0
    assert combined_loss(a, b, 0.25).item() == 3.5
    assert combined_loss(a, None).item() == 2.0
    assert combined_loss(None, b).item() == 4.0
    with pytest.raises(ValueError):
        combined_loss(None, None)
    with pytest.raises(ValueError):
        combined_loss(a, b, 1.5)


def test_alignment_loss_pos_weight_balances_classes():
    logits, labels = torch.tensor([0.3, -1.0, 2.0]), torch.tensor([1.0, 0.0, 0.0])
    expected = F.binary_cross_entropy_with_logits(logits, labels, pos_weight=torch.tensor(2.0))
    assert alignment_loss(logits, labels, 2.0).item() == pytest.approx(expected.item())
    manual = (2 * F.softplus(-logits[0]) + F.softplus(logits[1]) + F.softplus(logits[2])) / 3
    assert alignment_loss(logits, labels, 2.0).item() == pytest.approx(manual.item(), rel=1e-6)
    with pytest.raises(ValueError, match="pos_weight"):
        alignment_loss(logits, labels, 0.0)
