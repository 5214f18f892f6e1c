"""Totals of a run's logged history (the entries `altr.training.run_loop` appends every
`log_every` steps), for reports and benchmarks."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def window_steps(history: Sequence[dict[str, Any]]) -> list[int]:
    """Steps covered by each history entry: the trainer logs every log_every steps, with
    data_s / model_s / loss as per-step means over the steps since the previous entry."""
    steps, previous = [], 0
    for entry in history:
        step = int(entry["step"])
        if step <= previous:
            raise ValueError(f"training history: step {step} does not follow step {previous}")
        steps.append(step - previous)
        previous = step
    return steps


def history_summary(history: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Totals a report needs from TrainResult.history."""
    if not history:
        return {"steps": 0.0}
    n = window_steps(history)
    data_s = sum(k * float(h["data_s"]) for k, h in zip(n, history, strict=True))
    model_s = sum(k * float(h["model_s"]) for k, h in zip(n, history, strict=True))
    pairs = sum(k * (float(h["data_s"]) + float(h["model_s"])) * float(h["pairs_per_s"])
                for k, h in zip(n, history, strict=True))
    return {"steps": float(history[-1]["step"]), "final_loss": float(history[-1]["loss"]),
            "pairs_per_s": pairs / (data_s + model_s) if data_s + model_s > 0 else 0.0,
            "data_s": data_s, "model_s": model_s}
