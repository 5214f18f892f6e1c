"""The numbers pre-training is judged by, as pure functions of arrays: ROC AUC without
sklearn (the probability that a random positive scores above a random negative, ties
counting one half: the Mann-Whitney U statistic over n_pos * n_neg), AUC per negative kind,
pooled and within each instruction, the constant predictor's loss floor and the interaction
share of an alignment matrix (what each one means: altr.pretrain.diagnostics)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def _midranks(values: np.ndarray) -> np.ndarray:
    """1-based ranks with tied values sharing the mean of their ranks."""
    order = np.argsort(values, kind="stable")
    sorted_values = values[order]
    ranks = np.empty(len(values), dtype=np.float64)
    # boundaries of runs of equal values
    starts = np.flatnonzero(np.r_[True, sorted_values[1:] != sorted_values[:-1]])
    ends = np.r_[starts[1:], len(values)]
    for s, e in zip(starts, ends, strict=True):
        ranks[order[s:e]] = (s + 1 + e) / 2.0
    return ranks


def roc_auc(scores, labels) -> float:
    """AUC of `scores` (higher = more positive) for binary `labels` (1 positive, 0 negative).
    Raises ValueError on NaN scores, non-binary labels or a missing class."""
    s = np.asarray(scores, dtype=np.float64).ravel()
    y = np.asarray(labels).ravel()
    if s.shape != y.shape:
        raise ValueError(f"roc_auc: {s.size} scores but {y.size} labels")
    if not np.isfinite(s).all():
        raise ValueError("roc_auc: scores contain NaN or inf")
    if not np.isin(y, (0, 1)).all():
        raise ValueError("roc_auc: labels must be 0 or 1")
    positive = y == 1
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    if n_pos == 0 or n_neg == 0:
        raise ValueError(f"roc_auc needs both classes, got {n_pos} positives and {n_neg} negatives")
    ranks = _midranks(s)
    u = ranks[positive].sum() - n_pos * (n_pos + 1) / 2.0
    return float(u / (n_pos * n_neg))


HEADLINE_KINDS = ("pr", "rw")  # the paper's validation protocol


def constant_predictor_floor(n_positive: float, n_negative: float, pos_weight: float = 1.0) -> float:
    """Minimum over constant p of the mean weighted BCE over n_positive positives (weight
    pos_weight) and n_negative negatives; 2 n ln 2 / (n + 1) for 1:n with pos_weight n."""
    if n_positive <= 0 or n_negative <= 0:
        raise ValueError("the loss floor needs positives and negatives")
    wp = pos_weight * n_positive
    p = wp / (wp + n_negative)
    return float((-wp * math.log(p) - n_negative * math.log(1.0 - p)) / (n_positive + n_negative))


def interaction_share(A: np.ndarray) -> float:
    """Share of the variance of an (n tokens, m steps) matrix in its token x step interaction
    (0 when A is a sum of a token effect and a step effect; nan for a constant matrix)."""
    A = np.asarray(A, dtype=np.float64)
    if A.ndim != 2 or min(A.shape) < 2:
        raise ValueError(f"interaction_share needs an n x m matrix with n, m >= 2, got {A.shape}")
    centred = A - A.mean()
    interaction = centred - centred.mean(1, keepdims=True) - centred.mean(0, keepdims=True)
    total = float((centred**2).sum())
    return float((interaction**2).sum() / total) if total > 0 else math.nan


def auc_by_kind(scores: np.ndarray, labels: np.ndarray, kinds: Sequence[str]) -> dict[str, float]:
    """{kind: AUC of all positives against the negatives of that kind} for each kind present."""
    kinds_arr = np.asarray(kinds)
    positive = labels == 1
    out = {}
    for kind in sorted({str(k) for k in kinds_arr[~positive]}):  # plain str: checkpoints pickle keys
        keep = positive | (kinds_arr == kind)
        out[kind] = roc_auc(scores[keep], labels[keep])
    return out


def pooled_auc(scores: np.ndarray, labels: np.ndarray, kinds: Sequence[str], negative_kinds: Sequence[str]) -> float:
    """AUC of all positives against the negatives of `negative_kinds` (the headline: PR + RW)."""
    kinds_arr = np.asarray(kinds)
    keep = (labels == 1) | np.isin(kinds_arr, list(negative_kinds))
    return roc_auc(scores[keep], labels[keep])


def within_instruction_auc(
    scores: np.ndarray, labels: np.ndarray, kinds: Sequence[str], group_sizes: Sequence[int],
    negative_kinds: Sequence[str],
) -> float:
    """Mean over instructions of P(positive > own negative of `negative_kinds`), ties half;
    instructions without such negatives are skipped."""
    kinds_arr = np.asarray(kinds)
    values = []
    start = 0
    for size in group_sizes:
        s, y, k = scores[start : start + size], labels[start : start + size], kinds_arr[start : start + size]
        start += size
        negatives = s[(y == 0) & np.isin(k, list(negative_kinds))]
        if negatives.size and (y == 1).any():
            positive = s[y == 1][0]
            values.append(float((negatives < positive).mean() + 0.5 * (negatives == positive).mean()))
    if start != len(scores):
        raise ValueError(f"group sizes cover {start} pairs, scores have {len(scores)}")
    return float(np.mean(values)) if values else math.nan
