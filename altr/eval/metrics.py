"""Navigation metrics for agents and results files, computed by the native core.

Semantics (official Matterport3DSimulator R2R evaluation, REFERENCE.md): PL is the summed edge
length of the trajectory, NE the geodesic distance from its last viewpoint to the goal, success
is NE < 3 m (strict), oracle success min over visited viewpoints < 3 m, SPL uses the geodesic
start-goal distance. nDTW, SDTW and CLS follow google-research r4r, except that SDTW uses the
same strict success as SR; DTW and CLS read the trajectory with consecutive repeats collapsed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

import altr_core
from altr.eval.results import viewpoints_of

SUCCESS_DISTANCE = 3.0

#: Aggregate keys, in print order; the ones in `PERCENT_KEYS` are reported in percent.
METRIC_KEYS = ("PL", "NE", "SR", "OSR", "SPL", "nDTW", "SDTW", "CLS")
PERCENT_KEYS = ("SR", "OSR", "SPL", "nDTW", "SDTW", "CLS")
_PER_EPISODE = {
    "PL": "path_length",
    "NE": "nav_error",
    "SR": "success",
    "OSR": "oracle_success",
    "SPL": "spl",
    "nDTW": "ndtw",
    "SDTW": "sdtw",
    "CLS": "cls",
}


def _field(record: Any, name: str) -> Any:
    if isinstance(record, Mapping):
        return record[name]
    return getattr(record, name)


def _label(record: Any, index: int) -> str:
    for name in ("instr_id", "path_id"):
        try:
            return str(_field(record, name))
        except (KeyError, AttributeError):
            pass
    return str(index)


def episode_scores(
    world: altr_core.World,
    records: Sequence[Any],
    trajectories: Sequence[Any],
    *,
    success_distance: float = SUCCESS_DISTANCE,
) -> dict[str, np.ndarray]:
    """Per-episode metrics as arrays (see `altr_core.episode_metrics` for the keys).

    `records[i]` has `scan` and `path` (the reference, goal last) as attributes or keys: an
    `EvalEpisode`, an `altr.data` PathRecord / Instruction or a plain dict. `trajectories[i]` is
    a list of viewpoint ids or of official `[viewpoint, heading, elevation]` entries and must
    start at the reference start. Errors name the episode (its instr_id / path_id if any).
    """
    if len(records) != len(trajectories):
        raise ValueError(
            f"{len(records)} records but {len(trajectories)} trajectories; they must align"
        )
    ids = [_label(r, i) for i, r in enumerate(records)]
    scans = [str(_field(r, "scan")) for r in records]
    references = [list(_field(r, "path")) for r in records]
    paths = [viewpoints_of(t, f"episode {ids[i]!r}") for i, t in enumerate(trajectories)]
    return altr_core.episode_metrics(
        world, scans, paths, references, success_distance=success_distance, ids=ids
    )


def aggregate(scores: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Means over episodes under the keys PL, NE (metres) and SR, OSR, SPL, nDTW, SDTW, CLS
    (percent)."""
    n = len(scores["path_length"])
    if n == 0:
        raise ValueError("no episodes to aggregate")
    out = {}
    for key in METRIC_KEYS:
        value = float(np.mean(np.asarray(scores[_PER_EPISODE[key]], dtype=np.float64)))
        out[key] = 100.0 * value if key in PERCENT_KEYS else value
    return out


def evaluate(
    world: altr_core.World,
    records: Sequence[Any],
    trajectories: Sequence[Any],
    *,
    success_distance: float = SUCCESS_DISTANCE,
) -> dict[str, float]:
    """Aggregate metrics of aligned `records` and `trajectories` (see `episode_scores`)."""
    return aggregate(
        episode_scores(world, records, trajectories, success_distance=success_distance)
    )
