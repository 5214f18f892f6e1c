"""Evaluating a trained speaker on a validation split: corpus BLEU-4 of one generated
instruction per path (greedy, or beam search) against all of the path's instructions,
beside the nearest-train-instruction baseline on the same paths."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from altr.speaker.baseline import NearestTrainInstruction
from altr.speaker.config import SPLITS
from altr.speaker.inference import load_speaker, open_inputs
from altr.speaker.trainer import baseline_bleu, split_bleu
from altr.training import torch_threads


def evaluate_split(run_dir: str | Path, split: str, data_dir: str | Path, *, beam: int = 1,
                   device: str = "cpu") -> dict[str, Any]:
    from altr.data import DataDir

    if split not in SPLITS:
        raise ValueError(f"split {split!r}: the speaker is evaluated on {SPLITS} (the test split has no instructions)")
    if beam < 1:
        raise ValueError(f"--beam must be at least 1, got {beam}")
    started = time.perf_counter()
    model, cfg, vocab = load_speaker(run_dir, device)
    data = DataDir(data_dir)
    records = data.split(split)
    if not records:
        raise ValueError(f"{data.split_path(split)}: split {split!r} has no paths")
    inputs = open_inputs(data, cfg, vocab, sorted({r.scan for r in records}))
    with torch_threads(cfg.threads):  # the run's count: shared cores oversubscribe
        score, generated = split_bleu(model, inputs, records, cfg, beam=beam)
    baseline = NearestTrainInstruction(data.instructions("train"), inputs.geometry)
    return {"split": split, "paths": len(records), "beam": beam, "bleu4": score,
            "baseline_bleu4": baseline_bleu(baseline, records),
            "mean_words": sum(len(g.words) for g in generated) / len(generated),
            "ended": sum(g.ended for g in generated) / len(generated),
            "example": {"path_id": records[0].path_id, "generated": generated[0].text,
                        "reference": records[0].instructions[0]},
            "wall_s": time.perf_counter() - started}
