"""Native graph core of altr (Rust, via pyo3): navigation graphs, shortest paths,
negative mining, rewards and R2R metrics. See `_native.pyi` for the typed API."""

from altr_core._native import (
    Candidates,
    MinedNegativeArrays,
    Navigable,
    NoPathError,
    NotAnEdgeError,
    UnknownScanError,
    UnknownViewpointError,
    World,
    episode_metrics,
    load_world,
    mine_negatives,
    mine_negatives_arrays,
    step_rewards,
)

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
