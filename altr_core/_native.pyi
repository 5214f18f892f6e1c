"""Typed interface of the native module (checked by `python -m mypy.stubtest altr_core._native`)."""

import os
from collections.abc import Sequence
from typing import final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Candidates",
    "MinedNegativeArrays",
    "Navigable",
    "NoPathError",
    "NotAnEdgeError",
    "UnknownScanError",
    "UnknownViewpointError",
    "World",
    "episode_metrics",
    "load_world",
    "mine_negatives",
    "mine_negatives_arrays",
    "step_rewards",
]

# Subclasses of the built-in raised before they existed, so `except KeyError` still works.
class UnknownScanError(KeyError): ...
class UnknownViewpointError(KeyError): ...
class NotAnEdgeError(ValueError): ...
class NoPathError(ValueError): ...

@final
class Navigable:
    @property
    def viewpoint(self) -> str: ...
    @property
    def index(self) -> int: ...
    @property
    def heading(self) -> float: ...
    @property
    def elevation(self) -> float: ...
    @property
    def distance(self) -> float: ...
    @property
    def view_index(self) -> int: ...

@final
class Candidates:
    @property
    def index(self) -> npt.NDArray[np.int64]: ...
    @property
    def heading(self) -> npt.NDArray[np.float64]: ...
    @property
    def absolute_heading(self) -> npt.NDArray[np.float64]: ...
    @property
    def elevation(self) -> npt.NDArray[np.float64]: ...
    @property
    def distance(self) -> npt.NDArray[np.float64]: ...
    @property
    def view_index(self) -> npt.NDArray[np.int64]: ...
    @property
    def mask(self) -> npt.NDArray[np.bool_]: ...
    def __len__(self) -> int: ...

@final
class World:
    @property
    def scans(self) -> list[str]: ...
    def viewpoints(self, scan: str) -> list[str]: ...
    def distances(self, scan: str) -> npt.NDArray[np.float64]: ...
    def shortest_path(self, scan: str, start: str, goal: str) -> list[str]: ...
    def positions(self, scan: str) -> npt.NDArray[np.float64]: ...
    def edges(self, scan: str) -> npt.NDArray[np.int64]: ...
    def index_of(self, scan: str, viewpoint: str) -> int: ...
    def indices_of(self, scan: str, viewpoints: Sequence[str]) -> npt.NDArray[np.int64]: ...
    def navigable(self, scan: str, viewpoint: str) -> list[Navigable]: ...
    def candidates(
        self, scans: Sequence[str], viewpoints: Sequence[str], headings: Sequence[float]
    ) -> Candidates: ...
    def teacher_actions(
        self, scans: Sequence[str], viewpoints: Sequence[str], goals: Sequence[str]
    ) -> npt.NDArray[np.int64]: ...
    def next_hops(
        self, scans: Sequence[str], viewpoints: Sequence[str], goals: Sequence[str]
    ) -> list[str]: ...
    def path_length(self, scan: str, path: Sequence[str]) -> float: ...
    def is_walk(self, scan: str, path: Sequence[str]) -> bool: ...

def load_world(
    connectivity_dir: str | os.PathLike[str], scans: Sequence[str] | None = None
) -> World: ...

def episode_metrics(
    world: World,
    scans: Sequence[str],
    trajectories: Sequence[Sequence[str]],
    references: Sequence[Sequence[str]],
    *,
    success_distance: float = 3.0,
    ids: Sequence[str] | None = None,
) -> dict[str, npt.NDArray[np.float64] | npt.NDArray[np.bool_]]: ...
def step_rewards(
    world: World,
    scans: Sequence[str],
    trajectories: Sequence[Sequence[str]],
    goals: Sequence[str],
    *,
    success_distance: float = 3.0,
) -> npt.NDArray[np.float64]: ...

@final
class MinedNegativeArrays:
    KINDS: tuple[str, str, str]
    @property
    def counts(self) -> npt.NDArray[np.int64]: ...
    @property
    def positive_index(self) -> npt.NDArray[np.int64]: ...
    @property
    def kind(self) -> npt.NDArray[np.int8]: ...
    @property
    def paths(self) -> list[list[str]]: ...
    def __len__(self) -> int: ...

def mine_negatives(
    world: World,
    positives: Sequence[tuple[str, Sequence[str]]],
    *,
    ps: int = 4,
    rw: int = 3,
    pr: int = 3,
    min_distance: float = 5.0,
    seed: int = 0,
    threads: int | None = None,
) -> list[tuple[int, str, list[str]]]: ...
def mine_negatives_arrays(
    world: World,
    positives: Sequence[tuple[str, Sequence[str]]],
    *,
    ps: int = 4,
    rw: int = 3,
    pr: int = 3,
    min_distance: float = 5.0,
    seed: int = 0,
    threads: int | None = None,
) -> MinedNegativeArrays: ...

# For altr.bench only (not public API).
def _bench_all_pairs_checksum(world: World) -> float: ...
