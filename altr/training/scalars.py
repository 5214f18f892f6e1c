"""Training curves as files: every logged scalar of a run goes to `scalars.csv` beside its
checkpoint (one row per logged step, the columns fixed when the run starts, empty cells for
values not logged at that step) and, when the optional `tensorboard` package is installed,
to TensorBoard event files under `tensorboard/`.

A resumed run first drops the rows after the step it resumes from (they were logged by the
interrupted process and are logged again), and asks TensorBoard to purge them likewise, so
the curves of an interrupted-and-resumed run equal those of an uninterrupted one.
"""

from __future__ import annotations

import csv
import importlib.util
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

SCALARS_NAME = "scalars.csv"
TENSORBOARD_DIR = "tensorboard"


def tensorboard_available() -> bool:
    return importlib.util.find_spec("tensorboard") is not None


def read_scalars(path: str | Path) -> tuple[list[str], list[dict[str, float]]]:
    """(columns, rows) of a scalars CSV; empty cells are left out of a row."""
    with Path(path).open(newline="") as handle:
        reader = csv.DictReader(handle)
        columns = list(reader.fieldnames or [])
        rows = [{k: float(v) for k, v in row.items() if v not in ("", None)} for row in reader]
    return columns, rows


def _cell(value: float) -> str:
    """Full precision (repr round-trips a float); integers such as the epoch stay integers."""
    return str(value) if isinstance(value, int) else repr(float(value))


class ScalarLog:
    """Writes rows of named scalars; `columns` (after "step") are the only names accepted, so
    every file of a run has the same header. Use as a context manager, or call `close`."""

    def __init__(self, out_dir: Path, columns: Sequence[str], *, resume_step: int = 0,
                 tensorboard: bool | None = None):
        if "step" in columns or len(set(columns)) != len(columns):
            raise ValueError(f"scalar columns must be unique and exclude 'step', got {list(columns)}")
        self.path = Path(out_dir) / SCALARS_NAME
        self.columns = ["step", *columns]
        kept: list[dict[str, str]] = []
        if resume_step > 0 and self.path.is_file():
            with self.path.open(newline="") as handle:
                reader = csv.DictReader(handle)
                if reader.fieldnames == self.columns:
                    kept = [row for row in reader if int(row["step"]) <= resume_step]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._handle = self.path.open("w", newline="")
        self._writer = csv.DictWriter(self._handle, fieldnames=self.columns, extrasaction="raise")
        self._writer.writeheader()
        self._writer.writerows(kept)
        self._handle.flush()
        self._tb: Any = None
        if tensorboard is None:
            tensorboard = tensorboard_available()
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self._tb = SummaryWriter(str(Path(out_dir) / TENSORBOARD_DIR),
                                     purge_step=resume_step + 1 if resume_step > 0 else None)

    def write(self, step: int, values: Mapping[str, float]) -> None:
        """One row: `values` keyed by column name (a subset of the columns)."""
        unknown = sorted(set(values) - set(self.columns[1:]))
        if unknown:
            raise KeyError(f"scalars {unknown} are not among the run's columns {self.columns[1:]}")
        self._writer.writerow({"step": step, **{k: _cell(v) for k, v in values.items()}})
        self._handle.flush()  # a killed run keeps its curve up to the last step
        if self._tb is not None:
            for name, value in values.items():
                if math.isfinite(float(value)):
                    self._tb.add_scalar(name, float(value), step)

    def close(self) -> None:
        if not self._handle.closed:
            self._handle.close()
        if self._tb is not None:
            self._tb.close()
            self._tb = None

    def __enter__(self) -> ScalarLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
