"""R2R split files (`R2R_<split>.json`) read into typed, validated records.

A record that breaks the format is an error naming the file and the record (index and
path_id), never a silently skipped item. Unknown extra keys are ignored: R2R files in the wild
carry extras (e.g. pre-computed encodings) that the loader does not need.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class PathRecord:
    """One R2R path with its instructions. `path` holds only the start viewpoint in the test
    split; `distance` is nan where the file has none (the test split). `quality` and
    `corruption` are set only for augmented instructions (`R2R_aug.json` of a generated world:
    quality in [0, 1], 1 = faithful)."""

    path_id: int
    scan: str
    path: list[str]
    heading: float
    instructions: list[str]
    distance: float
    quality: float | None = None
    corruption: str | None = None


@dataclass(frozen=True)
class Instruction:
    """One instruction of a path: instr_id is "<path_id>_<k>" as in the official results
    format."""

    instr_id: str
    path_id: int
    scan: str
    path: list[str]
    heading: float
    text: str
    quality: float | None = None
    corruption: str | None = None


class RecordError(ValueError):
    """A split file or one of its records does not follow the R2R format."""


def read_json(path: Path) -> Any:
    """json.load with errors that name the file (and line/column for malformed JSON)."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            return json.load(handle)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: file not found") from None
    except json.JSONDecodeError as err:
        raise RecordError(
            f"{path}: malformed JSON at line {err.lineno} column {err.colno}: {err.msg}"
        ) from None
    except UnicodeDecodeError as err:
        raise RecordError(f"{path}: not UTF-8 text ({err})") from None


def _number(value: Any, where: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RecordError(f"{where}: {key!r} must be a number, got {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise RecordError(f"{where}: {key!r} is not finite ({value!r})")
    return number


def _string_list(value: Any, where: str, key: str) -> list[str]:
    if not isinstance(value, list) or not value:
        raise RecordError(f"{where}: {key!r} must be a non-empty list of strings")
    for i, item in enumerate(value):
        if not isinstance(item, str) or not item.strip():
            raise RecordError(f"{where}: {key}[{i}] must be a non-empty string, got {item!r}")
    return list(value)


def parse_record(item: Any, where: str) -> PathRecord:
    """Validate one JSON item of a split file. `where` names it in error messages."""
    if not isinstance(item, dict):
        raise RecordError(f"{where}: expected an object, got {type(item).__name__}")
    for key in ("scan", "path_id", "path", "heading", "instructions"):
        if key not in item:
            raise RecordError(f"{where}: missing key {key!r}")
    path_id = item["path_id"]
    if isinstance(path_id, bool) or not isinstance(path_id, int):
        raise RecordError(f"{where}: 'path_id' must be an integer, got {path_id!r}")
    where = f"{where} (path_id {path_id})"
    scan = item["scan"]
    if not isinstance(scan, str) or not scan:
        raise RecordError(f"{where}: 'scan' must be a non-empty string, got {scan!r}")
    distance = _number(item["distance"], where, "distance") if "distance" in item else math.nan
    quality = None
    if "quality" in item:
        quality = _number(item["quality"], where, "quality")
        if not 0.0 <= quality <= 1.0:
            raise RecordError(f"{where}: 'quality' must lie in [0, 1], got {quality}")
    corruption = item.get("corruption")
    if corruption is not None and not isinstance(corruption, str):
        raise RecordError(f"{where}: 'corruption' must be a string, got {corruption!r}")
    return PathRecord(
        path_id=path_id,
        scan=scan,
        path=_string_list(item["path"], where, "path"),
        heading=_number(item["heading"], where, "heading"),
        instructions=_string_list(item["instructions"], where, "instructions"),
        distance=distance,
        quality=quality,
        corruption=corruption,
    )


def _first_duplicate(records: list[PathRecord]) -> tuple[int, int] | None:
    """(first index, later index) of the first path_id that occurs twice, else None."""
    first: dict[int, int] = {}
    for i, record in enumerate(records):
        if record.path_id in first:
            return first[record.path_id], i
        first[record.path_id] = i
    return None


def load_split_file(path: Path) -> list[PathRecord]:
    """All records of one split file, validated; raises RecordError naming file and record.
    path_ids must be unique: instr_ids ("<path_id>_<k>") key results and scores, so a repeated
    path_id would make two episodes indistinguishable."""
    path = Path(path)
    data = read_json(path)
    if not isinstance(data, list):
        raise RecordError(
            f"{path}: expected a JSON list of path records, got {type(data).__name__}"
        )
    records = [parse_record(item, f"{path}: record {i}") for i, item in enumerate(data)]
    duplicate = _first_duplicate(records)
    if duplicate is not None:
        j, i = duplicate
        raise RecordError(
            f"{path}: record {i} (path_id {records[i].path_id}): duplicate path_id (first at record {j})"
        )
    return records


def to_instructions(records: list[PathRecord]) -> list[Instruction]:
    """One Instruction per instruction text, instr_id "<path_id>_<k>"; records sharing a
    path_id are refused (their instr_ids would collide)."""
    duplicate = _first_duplicate(records)
    if duplicate is not None:
        j, i = duplicate
        raise RecordError(
            f"records {j} and {i} share path_id {records[i].path_id}: their instr_ids would collide"
        )
    return [
        Instruction(
            instr_id=f"{record.path_id}_{k}",
            path_id=record.path_id,
            scan=record.scan,
            path=record.path,
            heading=record.heading,
            text=text,
            quality=record.quality,
            corruption=record.corruption,
        )
        for record in records
        for k, text in enumerate(record.instructions)
    ]
