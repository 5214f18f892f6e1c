"""Native graph core of altr (Rust, via pyo3): navigation graphs, shortest paths,
negative mining, rewards and R2R metrics. See `_native.pyi` for the typed API."""

from altr_core._native import *  # noqa: F403
from altr_core._native import World, load_world

__all__ = ["World", "load_world"]
