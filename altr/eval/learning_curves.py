"""Two rows' learning curves compared over seeds (the runs' curve.csv, altr.agents.curve):
where the cold agent overtakes the warm one, and how much each has learned on average over
the run (sample efficiency).

- `crossover_step`: the step from which the cold row's seed-mean curve stays at or above the
  warm row's to the end (linearly interpolated between the two curve points around the last
  sign change); 0 when the warm row never leads, None when it still leads at the last point.
- `crossover_interval`: its percentile interval over resamples of each row's seeds (with
  replacement), with the share of resamples in which the warm row still leads at the end.
- `mean_over_run`: the area under a curve over steps [0, last] divided by its length (the
  trapezoid rule), i.e. the curve's average; the sample-efficiency row compares it warm
  against cold, with an interval over resampled seeds. A warm start that only makes the agent
  learn faster shows here even when it ends below.

The curves score fixed subsets of the splits (altr.agents.curve), so their intervals resample
seeds only; the final verdicts, on every instruction, resample episodes too (altr.eval.paired).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from altr.eval.paired import Interval


def curve_matrix(curves: Sequence[Sequence[dict]], split: str = "val_unseen", metric: str = "SPL",
                 names: Sequence[str] = ()) -> tuple[np.ndarray, np.ndarray]:
    """(steps (T,), values (seeds, T)) of one split and metric from each seed's curve rows;
    every seed must have the same steps."""
    steps_of, values = [], []
    for k, rows in enumerate(curves):
        picked = sorted((int(r["step"]), float(r[metric])) for r in rows if r["split"] == split)
        if not picked:
            raise ValueError(f"{names[k] if names else k}: no {split} rows in its curve")
        steps_of.append(tuple(s for s, _ in picked))
        values.append([v for _, v in picked])
    if len(set(steps_of)) != 1:
        label = ", ".join(names) if names else "the runs"
        raise ValueError(f"{label}: the curves were evaluated at different steps")
    return np.asarray(steps_of[0], dtype=np.float64), np.asarray(values, dtype=np.float64)


def read_curves(releases: Sequence[Path]) -> list[list[dict]]:
    from altr.agents.curve import CURVE_NAME, read_curve

    missing = [str(r) for r in releases if not (Path(r) / CURVE_NAME).is_file()]
    if missing:
        raise FileNotFoundError(f"no {CURVE_NAME} in {', '.join(missing)}")
    return [read_curve(Path(r) / CURVE_NAME) for r in releases]


def crossover_step(steps: np.ndarray, warm: np.ndarray, cold: np.ndarray) -> float | None:
    """See the module docstring; `warm` and `cold` are (seeds, T) or (T,) curves."""
    lead = np.atleast_2d(warm).mean(axis=0) - np.atleast_2d(cold).mean(axis=0)
    if lead[-1] > 0:
        return None
    ahead = np.flatnonzero(lead > 0)
    if not len(ahead):
        return float(steps[0])
    i = int(ahead[-1])
    return float(steps[i] + (steps[i + 1] - steps[i]) * lead[i] / (lead[i] - lead[i + 1]))


def _seed_resamples(rng: np.random.Generator, n: int, resamples: int) -> np.ndarray:
    return rng.integers(0, n, size=(resamples, n))


def crossover_interval(steps: np.ndarray, warm: np.ndarray, cold: np.ndarray, *, resamples: int = 2000,
                       level: float = 0.95, seed: int = 0) -> dict:
    """{"step", "low", "high", "still_leading"}: the crossover of the seed means, its
    percentile interval over seed resamples that cross (None when fewer than half do), and the
    share of resamples in which the warm row still leads at the end."""
    warm, cold = np.atleast_2d(warm), np.atleast_2d(cold)
    rng = np.random.Generator(np.random.PCG64(seed))
    picks_w, picks_c = _seed_resamples(rng, len(warm), resamples), _seed_resamples(rng, len(cold), resamples)
    found = [crossover_step(steps, warm[w], cold[c]) for w, c in zip(picks_w, picks_c, strict=True)]
    crossed = np.asarray([f for f in found if f is not None])
    tail = (1.0 - level) / 2.0
    low = high = None
    if len(crossed) >= resamples / 2:
        low, high = (float(q) for q in np.quantile(crossed, [tail, 1.0 - tail]))
    return {"step": crossover_step(steps, warm, cold), "low": low, "high": high,
            "still_leading": 1.0 - len(crossed) / resamples, "seeds": [len(warm), len(cold)]}


def mean_over_run(steps: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The trapezoid-rule average of each curve (row) over [steps[0], steps[-1]]."""
    values = np.atleast_2d(values)
    widths = np.diff(steps)
    return ((values[:, 1:] + values[:, :-1]) / 2 * widths).sum(axis=1) / (steps[-1] - steps[0])


def mean_over_run_difference(steps: np.ndarray, warm: np.ndarray, cold: np.ndarray, *, resamples: int = 10_000,
                             level: float = 0.95, seed: int = 0) -> Interval:
    """Warm minus cold in `mean_over_run`, with a percentile interval over seed resamples."""
    area_w, area_c = mean_over_run(steps, warm), mean_over_run(steps, cold)
    rng = np.random.Generator(np.random.PCG64(seed))
    diffs = (area_w[_seed_resamples(rng, len(area_w), resamples)].mean(axis=1)
             - area_c[_seed_resamples(rng, len(area_c), resamples)].mean(axis=1))
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(diffs, [tail, 1.0 - tail])
    return Interval(float(area_w.mean() - area_c.mean()), float(low), float(high), level, resamples)
