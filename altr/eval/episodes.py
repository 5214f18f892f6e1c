"""The instructions of an R2R split as evaluation episodes (instr_id, scan, reference path).

Read from `R2R/R2R_<split>.json` with the data layer's split reader (`altr.data.records`, which
needs only the json module, not the native world), so the records are validated once, the same
way for training and scoring, and a repeated path_id is refused: one episode per instruction,
`instr_id = "<path_id>_<k>"` as in the official results format.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from altr.data.records import load_split_file, to_instructions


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
    records = load_split_file(path)
    for i, record in enumerate(records):
        if len(record.path) < 2:
            raise ValueError(
                f"{path}: record {i} (path_id {record.path_id}): the reference path has no goal (split {split!r})"
            )
    return [EvalEpisode(ins.instr_id, ins.scan, list(ins.path)) for ins in to_instructions(records)]
