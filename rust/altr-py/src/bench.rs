//! Helpers that exist for `altr.bench` only. Their Python names start with an underscore so
//! that they stay out of the public API (and out of `altr_core.__all__`).

use crate::world::World;
use pyo3::prelude::*;

/// Recomputes every scan's all-pairs shortest paths from the adjacency (scans and sources in
/// parallel, GIL released; stored matrices unchanged) and returns the sum of all finite
/// distances. Times the shortest-path work apart from JSON parsing, and cross-checks it.
#[pyfunction]
#[pyo3(name = "_bench_all_pairs_checksum")]
pub fn all_pairs_checksum(py: Python<'_>, world: &World) -> f64 {
    let inner = world.inner.clone();
    py.detach(|| inner.all_pairs_checksum())
}
