"""Paired comparison of two agents evaluated on the same episodes: is row A better than row B?

Both rows may hold several training seeds. Per episode, each row's success and SPL are
averaged over its seeds, so the comparison pairs episodes, not runs:
- `mcnemar`: the exact two-sided McNemar test on success, one per seed pair (seed k of A
  against seed k of B), on the discordant episodes (A succeeds and B fails, and the reverse);
- `bootstrap_difference`: a percentile bootstrap 95% interval of the mean per-episode
  difference A - B (SPL or success, seed-averaged), resampling episodes with a fixed seed.
A claim "A beats B" holds when the interval lies above zero, fails when it lies below zero
(B is better), and is inconclusive when it contains zero.

- `hierarchical_difference`: the same interval with the training seeds resampled too: each
  resample draws A's seeds and B's seeds with replacement, then the episodes (one draw shared
  by A and B, so episodes stay paired), and takes the difference of the seed-averaged means.
  This is the interval a verdict reads: with three seeds a row's spread over seeds (sd 0.6-1.5
  SPL here) is as large as its spread over episodes;
- `probability_of_improvement`: P(A > B) over seed pairs (Agarwal et al., "Deep RL at the
  Edge of the Statistical Precipice", NeurIPS 2021): the share of (seed of A, seed of B)
  pairs whose score A beats, ties counting half.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

VERDICTS = ("holds", "fails", "inconclusive")


@dataclass(frozen=True)
class McNemar:
    a_only: int  # episodes A succeeds on and B fails
    b_only: int
    p_value: float

    def to_dict(self) -> dict:
        return asdict(self)


def mcnemar(success_a: np.ndarray, success_b: np.ndarray) -> McNemar:
    """Exact two-sided McNemar test of paired binary outcomes (binomial on the discordant pairs)."""
    a, b = np.asarray(success_a, dtype=bool), np.asarray(success_b, dtype=bool)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"mcnemar: paired outcomes must be two 1-d arrays of one length, got {a.shape} and {b.shape}")
    a_only, b_only = int((a & ~b).sum()), int((~a & b).sum())
    n, k = a_only + b_only, min(a_only, b_only)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n if n else 1.0
    return McNemar(a_only, b_only, min(1.0, 2.0 * tail))


@dataclass(frozen=True)
class Interval:
    mean: float
    low: float
    high: float
    level: float
    resamples: int

    def verdict(self) -> str:
        """"holds" if the interval lies above zero, "fails" below it, else "inconclusive"."""
        if self.low > 0:
            return "holds"
        if self.high < 0:
            return "fails"
        return "inconclusive"

    def to_dict(self) -> dict:
        return {**asdict(self), "verdict": self.verdict()}


def bootstrap_difference(values_a: np.ndarray, values_b: np.ndarray, *, resamples: int = 10_000,
                         level: float = 0.95, seed: int = 0) -> Interval:
    """Percentile bootstrap interval of mean(values_a - values_b) over paired episodes."""
    a, b = np.asarray(values_a, dtype=np.float64), np.asarray(values_b, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 1 or len(a) == 0:
        raise ValueError(f"bootstrap_difference: two non-empty 1-d arrays of one length, got {a.shape} and {b.shape}")
    diff = a - b
    rng = np.random.Generator(np.random.PCG64(seed))
    means = np.empty(resamples)
    for start in range(0, resamples, 1000):  # chunks keep memory at 1000 x n
        stop = min(resamples, start + 1000)
        means[start:stop] = diff[rng.integers(0, len(diff), size=(stop - start, len(diff)))].mean(axis=1)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return Interval(float(diff.mean()), float(low), float(high), level, resamples)


def hierarchical_difference(rows_a: np.ndarray, rows_b: np.ndarray, *, resamples: int = 10_000,
                            level: float = 0.95, seed: int = 0) -> Interval:
    """Percentile interval of mean(A) - mean(B) for (seeds, episodes) arrays of per-episode
    values over the same episodes, resampling seeds within each row, then episodes (module
    docstring). With one seed per row it is the episode bootstrap."""
    a, b = np.atleast_2d(np.asarray(rows_a, dtype=np.float64)), np.atleast_2d(np.asarray(rows_b, dtype=np.float64))
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or a.shape[1] == 0 or not len(a) or not len(b):
        raise ValueError(f"hierarchical_difference: two (seeds, episodes) arrays over the same episodes, "
                         f"got {a.shape} and {b.shape}")
    n = a.shape[1]
    rng = np.random.Generator(np.random.PCG64(seed))
    means = np.empty(resamples)
    for start in range(0, resamples, 500):
        stop = min(resamples, start + 500)
        k = stop - start
        # Seed weights: how often each seed is drawn, over the row's seed count.
        weights_a = np.stack([np.bincount(rng.integers(0, len(a), len(a)), minlength=len(a)) for _ in range(k)]) / len(a)
        weights_b = np.stack([np.bincount(rng.integers(0, len(b), len(b)), minlength=len(b)) for _ in range(k)]) / len(b)
        diff = weights_a @ a - weights_b @ b  # (k, episodes): each resample's seed-averaged difference
        episodes = rng.integers(0, n, size=(k, n))
        means[start:stop] = np.take_along_axis(diff, episodes, axis=1).mean(axis=1)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return Interval(float(a.mean() - b.mean()), float(low), float(high), level, resamples)


def probability_of_improvement(scores_a: Sequence[float], scores_b: Sequence[float]) -> float:
    """P(A > B): the share of seed pairs (i, j) with a_i > b_j, ties counting half."""
    a, b = np.asarray(scores_a, dtype=np.float64), np.asarray(scores_b, dtype=np.float64)
    if a.ndim != 1 or b.ndim != 1 or not len(a) or not len(b):
        raise ValueError("probability_of_improvement: one score per seed for each row")
    return float(((a[:, None] > b[None, :]) + 0.5 * (a[:, None] == b[None, :])).mean())


def compare_rows(row_a: Sequence[Mapping[str, np.ndarray]], row_b: Sequence[Mapping[str, np.ndarray]],
                 *, percent: bool = True, seed: int = 0) -> dict:
    """A against B, each a list of per-seed episode scores (altr.eval.episode_scores, episodes
    in one order): per-seed SR and SPL, their mean and sd, McNemar per seed pair, and for SR
    and SPL the hierarchical interval of the difference ("<key>_difference", the one verdicts
    read), the episode-only interval ("<key>_episodes_only") and P(A > B) over seed pairs
    ("<key>_P_improvement")."""
    if not row_a or not row_b:
        raise ValueError("compare_rows: each row needs at least one seed")
    lengths = {len(s["success"]) for s in (*row_a, *row_b)}
    if len(lengths) != 1:
        raise ValueError(f"compare_rows: the runs were scored on different episode counts {sorted(lengths)}")
    scale = 100.0 if percent else 1.0
    out: dict = {"episodes": lengths.pop()}
    for name, row in (("a", row_a), ("b", row_b)):
        sr = [scale * float(np.mean(s["success"])) for s in row]
        spl = [scale * float(np.mean(s["spl"])) for s in row]
        out[name] = {"seeds": len(row), "SR": sr, "SPL": spl, "SR_mean": float(np.mean(sr)),
                     "SR_sd": float(np.std(sr, ddof=1)) if len(sr) > 1 else 0.0,
                     "SPL_mean": float(np.mean(spl)), "SPL_sd": float(np.std(spl, ddof=1)) if len(spl) > 1 else 0.0}
    # Seed k against seed k; a row with more seeds keeps its extra ones out of these tests
    pairs = zip(row_a[: len(row_b)], row_b[: len(row_a)], strict=True)
    out["mcnemar_per_seed"] = [mcnemar(a["success"], b["success"]).to_dict() for a, b in pairs]
    for key, field in (("SR", "success"), ("SPL", "spl")):
        mean_a = np.mean([np.asarray(s[field], dtype=np.float64) for s in row_a], axis=0)
        mean_b = np.mean([np.asarray(s[field], dtype=np.float64) for s in row_b], axis=0)
        interval = bootstrap_difference(scale * mean_a, scale * mean_b, seed=seed)
        out[f"{key}_episodes_only"] = interval.to_dict()
        seeds_a = np.stack([np.asarray(s[field], dtype=np.float64) for s in row_a])
        seeds_b = np.stack([np.asarray(s[field], dtype=np.float64) for s in row_b])
        out[f"{key}_difference"] = hierarchical_difference(scale * seeds_a, scale * seeds_b, seed=seed).to_dict()
        out[f"{key}_P_improvement"] = probability_of_improvement(out["a"][key], out["b"][key])
    return out
