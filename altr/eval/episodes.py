"""The instructions of an R2R split as evaluation episodes (instr_id, scan, reference path).

Read straight from `R2R/R2R_<split>.json` so that evaluation needs nothing but the json
module: one episode per instruction, `instr_id = "<path_id>_<k>"` as in the official results
format.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class EvalEpisode:
    """One instruction to score: its id, its scan and the reference path (goal = last)."""

    instr_id: str
    scan: str
    path: list[str]


def split_file(data_dir: Path | str, split: str) -> Path:
    """`<data_dir>/R2R/R2R_<split>.json`; the test split is refused (it has no goals)."""
    if split == "test":
        raise ValueError(
            "the R2R test split has no goals (its paths hold the start viewpoint only), so it "
            "cannot be scored locally: submit results to the R2R leaderboard instead"
        )
    path = Path(data_dir) / "R2R" / f"R2R_{split}.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such split file (split {split!r})")
    return path


def split_episodes(data_dir: Path | str, split: str) -> list[EvalEpisode]:
    """All instructions of a split as episodes, in file order."""
    path = split_file(data_dir, split)
    try:
        items = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: malformed JSON: {err}") from err
    if not isinstance(items, list):
        raise ValueError(f"{path}: expected a list of R2R path records")
    episodes = []
    for i, item in enumerate(items):
        where = f"{path} item {i}"
        try:
            path_id, scan, ref = item["path_id"], item["scan"], item["path"]
            n_instr = len(item["instructions"])
        except (KeyError, TypeError) as err:
            raise ValueError(f"{where}: missing or invalid field {err}") from err
        if not (isinstance(scan, str) and isinstance(ref, list) and len(ref) >= 1):
            raise ValueError(f"{where}: 'scan' must be a string and 'path' a non-empty list")
        if len(ref) < 2:
            raise ValueError(f"{where}: the reference path has no goal (split {split!r})")
        for k in range(n_instr):
            episodes.append(EvalEpisode(f"{path_id}_{k}", scan, list(ref)))
    return episodes
