//! Batched per-episode navigation metrics, returned as numpy arrays.

use crate::errors::to_py;
use crate::world::World;
use altr_core::metrics::{score_episodes, Episode, EpisodeMetrics};
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Per-episode R2R metrics with the official semantics (strict success < success_distance,
/// SPL with the geodesic start-goal distance) plus nDTW, SDTW (strict success as well) and CLS.
/// `trajectories[i]` is the agent's viewpoint sequence (repeats allowed, must start at the
/// reference start and move only along edges), `references[i]` the reference path whose last
/// viewpoint is the goal. `ids` label episodes in error messages (default: their positions).
/// Returns a dict of 1-D arrays: path_length, nav_error, oracle_error, shortest_distance,
/// spl, ndtw, sdtw, cls (float64) and success, oracle_success (bool).
#[pyfunction]
#[pyo3(signature = (world, scans, trajectories, references, *, success_distance=3.0, ids=None))]
pub fn episode_metrics<'py>(
    py: Python<'py>,
    world: &World,
    scans: Vec<String>,
    trajectories: Vec<Vec<String>>,
    references: Vec<Vec<String>>,
    success_distance: f64,
    ids: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = scans.len();
    let id_count = ids.as_ref().map_or(n, Vec::len);
    if trajectories.len() != n || references.len() != n || id_count != n {
        return Err(PyValueError::new_err(format!(
            "scans, trajectories, references (and ids) must have the same length, got {n}, {}, {} and {id_count}",
            trajectories.len(),
            references.len(),
        )));
    }
    let ids = ids.unwrap_or_else(|| (0..n).map(|i| i.to_string()).collect());
    let episodes: Vec<Episode> = ids
        .into_iter()
        .zip(scans)
        .zip(trajectories.into_iter().zip(references))
        .map(|((id, scan), (trajectory, reference))| Episode {
            id,
            scan,
            trajectory,
            reference,
        })
        .collect();
    let inner = world.inner.clone();
    let metrics = py
        .detach(|| score_episodes(&inner, &episodes, success_distance))
        .map_err(to_py)?;
    let out = PyDict::new(py);
    let column = |f: fn(&EpisodeMetrics) -> f64| metrics.iter().map(f).collect::<Vec<f64>>();
    out.set_item("path_length", column(|m| m.path_length).into_pyarray(py))?;
    out.set_item("nav_error", column(|m| m.nav_error).into_pyarray(py))?;
    out.set_item("oracle_error", column(|m| m.oracle_error).into_pyarray(py))?;
    out.set_item(
        "shortest_distance",
        column(|m| m.shortest_distance).into_pyarray(py),
    )?;
    out.set_item(
        "success",
        metrics
            .iter()
            .map(|m| m.success)
            .collect::<Vec<bool>>()
            .into_pyarray(py),
    )?;
    out.set_item(
        "oracle_success",
        metrics
            .iter()
            .map(|m| m.oracle_success)
            .collect::<Vec<bool>>()
            .into_pyarray(py),
    )?;
    out.set_item("spl", column(|m| m.spl).into_pyarray(py))?;
    out.set_item("ndtw", column(|m| m.ndtw).into_pyarray(py))?;
    out.set_item("sdtw", column(|m| m.sdtw).into_pyarray(py))?;
    out.set_item("cls", column(|m| m.cls).into_pyarray(py))?;
    Ok(out)
}
