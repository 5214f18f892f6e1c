//! `World`: the loaded navigation graphs, read-only from Python.

use crate::errors::to_py;
use crate::navigation::{self, Navigable};
use altr_core::World as CoreWorld;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Navigation graphs of a set of Matterport3D scans, with all-pairs geodesic distances.
/// Viewpoints of a scan have indices 0..n-1 in the order of `viewpoints(scan)`; every array
/// method uses that order.
#[pyclass(module = "altr_core", frozen)]
pub struct World {
    pub inner: Arc<CoreWorld>,
}

impl World {
    fn graph(&self, scan: &str) -> PyResult<&altr_core::ScanGraph> {
        self.inner.scan(scan).map_err(to_py)
    }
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
        Ok(self.graph(scan)?.viewpoints().to_vec())
    }

    /// n x n geodesic distances in metres (`inf` where unreachable), as float64.
    fn distances<'py>(&self, py: Python<'py>, scan: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let graph = self.graph(scan)?;
        let n = graph.len();
        let flat = numpy::PyArray1::from_slice(py, graph.distance_matrix());
        flat.reshape([n, n])
    }

    /// n x 3 pose translations (x, y, z; z up) in metres, as float64.
    fn positions<'py>(&self, py: Python<'py>, scan: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let graph = self.graph(scan)?;
        let flat: Vec<f64> = graph.positions().iter().flatten().copied().collect();
        numpy::PyArray1::from_vec(py, flat).reshape([graph.len(), 3])
    }

    /// Undirected edges as an (E, 2) int64 array of index pairs (i, j), i < j, sorted.
    fn edges<'py>(&self, py: Python<'py>, scan: &str) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let edges = self.graph(scan)?.edges();
        let flat: Vec<i64> = edges
            .iter()
            .flat_map(|&(a, b)| [a as i64, b as i64])
            .collect();
        numpy::PyArray1::from_vec(py, flat).reshape([edges.len(), 2])
    }

    /// Index of `viewpoint` in `viewpoints(scan)`.
    fn index_of(&self, scan: &str, viewpoint: &str) -> PyResult<usize> {
        self.graph(scan)?.index_of(viewpoint).map_err(to_py)
    }

    /// Indices of several viewpoints of `scan`, as int64.
    fn indices_of<'py>(
        &self,
        py: Python<'py>,
        scan: &str,
        viewpoints: Vec<String>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let indices = self.graph(scan)?.indices_of(&viewpoints).map_err(to_py)?;
        Ok(indices
            .into_iter()
            .map(|i| i as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// A shortest path from `start` to `goal` as viewpoint ids (both included).
    fn shortest_path(&self, scan: &str, start: &str, goal: &str) -> PyResult<Vec<String>> {
        let graph = self.graph(scan)?;
        let (s, g) = (
            graph.index_of(start).map_err(to_py)?,
            graph.index_of(goal).map_err(to_py)?,
        );
        let path = graph
            .shortest_path(s, g)
            .ok_or_else(|| to_py(graph.no_path(s, g)))?;
        Ok(path
            .into_iter()
            .map(|i| graph.viewpoints()[i].clone())
            .collect())
    }

    /// Navigable directions from `viewpoint`, ordered by neighbour index.
    fn navigable(&self, scan: &str, viewpoint: &str) -> PyResult<Vec<Navigable>> {
        navigation::navigable(&self.inner, scan, viewpoint)
    }

    /// Batched candidates of B agents (see `Candidates`): the navigable directions from
    /// each `viewpoints[b]` of `scans[b]`, headings relative to `headings[b]` (radians).
    /// Unknown scans / viewpoints raise KeyError and non-finite headings ValueError, naming
    /// the agent; ragged inputs raise ValueError.
    fn candidates(
        &self,
        py: Python<'_>,
        scans: Vec<String>,
        viewpoints: Vec<String>,
        headings: Vec<f64>,
    ) -> PyResult<crate::candidates::Candidates> {
        crate::candidates::candidates(py, &self.inner, scans, viewpoints, headings)
    }

    /// Batched teacher: for each (scan, viewpoint, goal), the position in
    /// `navigable(scan, viewpoint)` of the next hop of a shortest path to the goal, or -1 when
    /// the viewpoint is the goal (stop). int64 array; unreachable goals raise ValueError.
    fn teacher_actions<'py>(
        &self,
        py: Python<'py>,
        scans: Vec<String>,
        viewpoints: Vec<String>,
        goals: Vec<String>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let queries = navigation::queries(scans, viewpoints, goals)?;
        navigation::teacher_actions(py, &self.inner, queries)
    }

    /// Batched teacher as viewpoint ids: the next hop of a shortest path to each goal (the
    /// viewpoint itself when it is the goal).
    fn next_hops(
        &self,
        py: Python<'_>,
        scans: Vec<String>,
        viewpoints: Vec<String>,
        goals: Vec<String>,
    ) -> PyResult<Vec<String>> {
        let queries = navigation::queries(scans, viewpoints, goals)?;
        navigation::next_hops(py, &self.inner, queries)
    }

    /// Length in metres of a walk (repeated viewpoints add 0); ValueError naming the scan and
    /// both viewpoints for a move that is not an edge.
    fn path_length(&self, scan: &str, path: Vec<String>) -> PyResult<f64> {
        let graph = self.graph(scan)?;
        if path.is_empty() {
            return Err(PyValueError::new_err(format!("scan '{scan}': empty path")));
        }
        let indices = graph.indices_of(&path).map_err(to_py)?;
        graph.path_length(&indices).map_err(to_py)
    }

    /// Whether `path` is a non-empty sequence of viewpoints in which every move is an edge or
    /// a stay; unknown viewpoints raise KeyError.
    fn is_walk(&self, scan: &str, path: Vec<String>) -> PyResult<bool> {
        let graph = self.graph(scan)?;
        let indices = graph.indices_of(&path).map_err(to_py)?;
        Ok(graph.is_walk(&indices))
    }

    fn __repr__(&self) -> String {
        format!("World({} scans)", self.inner.scans().len())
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
