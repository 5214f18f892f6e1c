"""Typed interface of the native module (checked by `python -m mypy.stubtest altr_core._native`)."""

import os
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

class World:
    @property
    def scans(self) -> list[str]: ...
    def viewpoints(self, scan: str) -> list[str]: ...
    def distances(self, scan: str) -> npt.NDArray[np.float64]: ...
    def shortest_path(self, scan: str, start: str, goal: str) -> list[str]: ...

def load_world(
    connectivity_dir: str | os.PathLike[str], scans: Sequence[str] | None = None
) -> World: ...
