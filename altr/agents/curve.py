"""An agent run's learning curve: greedy SR / SPL / NE on fixed subsets of R2R train and the
validation splits at step 0, every `eval_every` steps and at the last step, with the encoder
diagnostics (altr.agents.diagnostics), kept in the run's evaluations and written as curve.csv.

The subsets are the same for every run: `curve_subset` draws N instructions of a split with
numpy's PCG64 seeded by CURVE_SEED (not the run's seed), in split-file order, so every cold
and warm run, whatever its seed, is scored on the same episodes at every point.

curve.csv has one row per (step, split): step, split, SR, SPL, NE (percent / metres), then
the step's diagnostics: per encoder the share of gate pre-activations above 3, of cell tanh
outputs above 0.95 and the LSTM's total norm, then the norm of every LSTM tensor.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

CURVE_SEED = 2019
CURVE_SPLITS = ("train", "val_seen", "val_unseen")
CURVE_NAME = "curve.csv"
PREFIX = "curve/"
DIAGNOSTICS_BATCH = 64  # the first instructions of the train subset: the fixed diagnostics batch


def curve_subset(instructions: Sequence, n: int) -> list:
    """The same `n` instructions of a split for every run (all of them when it has fewer)."""
    if n >= len(instructions):
        return list(instructions)
    picked = np.random.default_rng(CURVE_SEED).choice(len(instructions), size=n, replace=False)
    return [instructions[i] for i in sorted(picked)]


def curve_names(model, splits: Sequence[str]) -> list[str]:
    """The keys `curve_point` returns, in its order (the scalars CSV's columns)."""
    from altr.agents.diagnostics import SHARE_NAMES, lstm_tensor_norms

    names = [f"{PREFIX}{split}/{k}" for split in splits for k in ("SR", "SPL", "NE")]
    names += [f"{PREFIX}{encoder}/{k}" for encoder in ("language", "visual") for k in SHARE_NAMES]
    names += [f"{PREFIX}{encoder}/lstm_norm" for encoder in ("language", "visual")]
    return names + [f"{PREFIX}norm/{k}" for k in lstm_tensor_norms(model)]


def curve_point(model, agent_data, subsets: Mapping[str, Sequence], cfg) -> dict[str, float]:
    """One evaluation of the curve: "curve/<split>/<SR|SPL|NE>" for each subset and
    "curve/<diagnostic>" for the encoders."""
    from altr.agents.diagnostics import diagnostics_row, encoder_diagnostics
    from altr.agents.trainer import greedy_metrics

    out: dict[str, float] = {}
    for split, instructions in subsets.items():
        metrics = greedy_metrics(model, agent_data, instructions, cfg)
        out.update({f"{PREFIX}{split}/{k}": float(metrics[k]) for k in ("SR", "SPL", "NE")})
    diagnostics = encoder_diagnostics(model, agent_data, list(subsets["train"])[:DIAGNOSTICS_BATCH], cfg)
    out.update({f"{PREFIX}{k}": v for k, v in diagnostics_row(diagnostics).items()})
    out.update({f"{PREFIX}norm/{k}": v for k, v in diagnostics["norms"].items()})
    return out


def curve_rows(evals: Sequence[Mapping[str, Any]], metrics_key: str = "val_metrics") -> list[dict[str, Any]]:
    """curve.csv's rows from a run's evaluations (those that carry curve points)."""
    rows = []
    for entry in evals:
        point = {k[len(PREFIX):]: v for k, v in entry[metrics_key].items() if k.startswith(PREFIX)}
        if not point:
            continue
        splits = [s for s in CURVE_SPLITS if f"{s}/SR" in point]
        shared = {k: v for k, v in point.items() if k.split("/")[0] not in splits}
        for split in splits:
            rows.append({"step": entry["step"], "split": split,
                         **{k: point[f"{split}/{k}"] for k in ("SR", "SPL", "NE")}, **shared})
    return rows


def write_curve(path: Path, evals: Sequence[Mapping[str, Any]]) -> Path | None:
    """curve.csv of a run's evaluations; None (nothing written) when none is a curve point."""
    rows = curve_rows(evals)
    if not rows:
        return None
    columns = list(rows[0])
    with Path(path).open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})  # round-trips
    return Path(path)


def read_curve(path: Path) -> list[dict[str, Any]]:
    """curve.csv's rows, numbers as floats (step as int)."""
    with Path(path).open(newline="") as handle:
        return [{k: (int(v) if k == "step" else v if k == "split" else float(v)) for k, v in row.items()}
                for row in csv.DictReader(handle)]
