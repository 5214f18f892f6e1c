"""The official R2R results format: a JSON list of
`{"instr_id": "<path_id>_<k>", "trajectory": [[viewpoint, heading, elevation], ...]}`."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from altr.eval.episodes import EvalEpisode


def viewpoints_of(trajectory: Any, where: str) -> list[str]:
    """The viewpoint ids of a trajectory given either as ids or as official
    `[viewpoint, heading, elevation]` entries; anything else is a ValueError naming `where`."""
    if isinstance(trajectory, str | bytes) or not isinstance(trajectory, Sequence):
        raise ValueError(f"{where}: the trajectory must be a list, got {type(trajectory).__name__}")
    if len(trajectory) == 0:
        raise ValueError(f"{where}: empty trajectory")
    out = []
    for step, entry in enumerate(trajectory):
        if isinstance(entry, str):
            out.append(entry)
            continue
        if not isinstance(entry, Sequence) or len(entry) != 3:
            raise ValueError(
                f"{where} step {step}: expected [viewpoint, heading, elevation], got {entry!r}"
            )
        viewpoint, heading, elevation = entry
        if not isinstance(viewpoint, str):
            raise ValueError(f"{where} step {step}: viewpoint must be a string, got {viewpoint!r}")
        for name, value in (("heading", heading), ("elevation", elevation)):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise ValueError(
                    f"{where} step {step}: {name} must be a finite number, got {value!r}"
                )
        out.append(viewpoint)
    return out


def load_results(path: Path | str) -> dict[str, list[str]]:
    """instr_id -> viewpoint sequence of a results file; duplicates and malformed entries are
    ValueErrors naming the file and the instruction."""
    path = Path(path)
    try:
        items = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: results file not found") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: malformed JSON: {err}") from err
    if not isinstance(items, list):
        raise ValueError(f"{path}: expected a list of {{instr_id, trajectory}} objects")
    results: dict[str, list[str]] = {}
    for i, item in enumerate(items):
        if not isinstance(item, dict) or "instr_id" not in item or "trajectory" not in item:
            raise ValueError(f"{path} item {i}: expected an object with instr_id and trajectory")
        instr_id = str(item["instr_id"])
        if instr_id in results:
            raise ValueError(f"{path}: instr_id {instr_id!r} appears more than once")
        results[instr_id] = viewpoints_of(item["trajectory"], f"{path} instr_id {instr_id!r}")
    return results


def match_results(
    episodes: Sequence[EvalEpisode], results: dict[str, list[str]], split: str = "the split"
) -> list[list[str]]:
    """The trajectory of every episode, in episode order. Every instruction of the split must
    be present (as in the official evaluation); results for other instructions are ignored."""
    missing = [e.instr_id for e in episodes if e.instr_id not in results]
    if missing:
        shown = ", ".join(missing[:20]) + (", ..." if len(missing) > 20 else "")
        raise ValueError(
            f"results are missing {len(missing)} of the {len(episodes)} instructions of "
            f"{split}: {shown}"
        )
    return [results[e.instr_id] for e in episodes]
