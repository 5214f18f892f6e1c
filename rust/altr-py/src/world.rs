//! `World`: the loaded navigation graphs, read-only from Python.

use crate::errors::to_py;
use altr_core::World as CoreWorld;
use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Navigation graphs of a set of Matterport3D scans, with all-pairs geodesic distances.
#[pyclass(module = "altr_core", frozen)]
pub struct World {
    pub inner: Arc<CoreWorld>,
}

#[pymethods]
impl World {
    /// Scan ids, sorted.
    #[getter]
    fn scans(&self) -> Vec<String> {
        self.inner.scan_names()
    }

    /// Included viewpoint ids of `scan` in index order (the row order of `distances`).
    fn viewpoints(&self, scan: &str) -> PyResult<Vec<String>> {
        Ok(self.inner.scan(scan).map_err(to_py)?.viewpoints.clone())
    }

    /// n x n geodesic distances in metres (`inf` where unreachable), as float64.
    fn distances<'py>(&self, py: Python<'py>, scan: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let graph = self.inner.scan(scan).map_err(to_py)?;
        let n = graph.len();
        let flat = numpy::PyArray1::from_slice(py, graph.distance_matrix());
        flat.reshape([n, n])
    }

    /// A shortest path from `start` to `goal` as viewpoint ids (both included).
    fn shortest_path(&self, scan: &str, start: &str, goal: &str) -> PyResult<Vec<String>> {
        let graph = self.inner.scan(scan).map_err(to_py)?;
        let (s, g) = (
            graph.index_of(start).map_err(to_py)?,
            graph.index_of(goal).map_err(to_py)?,
        );
        let path = graph.shortest_path(s, g).ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "scan '{scan}': '{goal}' is not reachable from '{start}'"
            ))
        })?;
        Ok(path.into_iter().map(|i| graph.viewpoints[i].clone()).collect())
    }

    fn __repr__(&self) -> String {
        format!("World({} scans)", self.inner.scans.len())
    }
}

/// Loads the connectivity graphs of `scans` (all `*_connectivity.json` files when `None`)
/// from `connectivity_dir`.
#[pyfunction]
#[pyo3(signature = (connectivity_dir, scans=None))]
pub fn load_world(
    py: Python<'_>,
    connectivity_dir: PathBuf,
    scans: Option<Vec<String>>,
) -> PyResult<World> {
    let world = py
        .detach(|| CoreWorld::load(&connectivity_dir, scans.as_deref()))
        .map_err(to_py)?;
    Ok(World {
        inner: Arc::new(world),
    })
}
