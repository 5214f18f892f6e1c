//! Navigable directions and the batched teacher, for agents and data loaders.

use crate::errors::to_py;
use altr_core::navigation::{self, TeacherQuery};
use altr_core::World as CoreWorld;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// One navigable direction from a viewpoint: the neighbour, the absolute heading towards it
/// (radians in [0, 2 pi), from +y clockwise), its elevation (radians from the horizontal),
/// the 3-D distance in metres and the panoramic view (0-35) it falls in.
#[pyclass(module = "altr_core", frozen, get_all)]
pub struct Navigable {
    /// Neighbouring viewpoint id.
    pub viewpoint: String,
    /// Index of the neighbour in `World.viewpoints(scan)`.
    pub index: usize,
    pub heading: f64,
    pub elevation: f64,
    pub distance: f64,
    pub view_index: usize,
}

#[pymethods]
impl Navigable {
    fn __repr__(&self) -> String {
        format!(
            "Navigable(viewpoint='{}', heading={:.4}, elevation={:.4}, distance={:.3}, view_index={})",
            self.viewpoint, self.heading, self.elevation, self.distance, self.view_index
        )
    }
}

pub fn navigable(world: &CoreWorld, scan: &str, viewpoint: &str) -> PyResult<Vec<Navigable>> {
    let graph = world.scan(scan).map_err(to_py)?;
    let at = graph.index_of(viewpoint).map_err(to_py)?;
    Ok(navigation::navigable(graph, at)
        .into_iter()
        .map(|d| Navigable {
            viewpoint: graph.viewpoints()[d.neighbour].clone(),
            index: d.neighbour,
            heading: d.heading,
            elevation: d.elevation,
            distance: d.distance,
            view_index: d.view_index,
        })
        .collect())
}

pub fn queries(
    scans: Vec<String>,
    viewpoints: Vec<String>,
    goals: Vec<String>,
) -> PyResult<Vec<TeacherQuery>> {
    if scans.len() != viewpoints.len() || scans.len() != goals.len() {
        return Err(PyValueError::new_err(format!(
            "scans, viewpoints and goals must have the same length, got {}, {} and {}",
            scans.len(),
            viewpoints.len(),
            goals.len()
        )));
    }
    Ok(scans
        .into_iter()
        .zip(viewpoints)
        .zip(goals)
        .map(|((scan, viewpoint), goal)| TeacherQuery {
            scan,
            viewpoint,
            goal,
        })
        .collect())
}

pub fn teacher_actions<'py>(
    py: Python<'py>,
    world: &CoreWorld,
    queries: Vec<TeacherQuery>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let moves = py
        .detach(|| navigation::teacher_moves(world, &queries))
        .map_err(to_py)?;
    let actions: Vec<i64> = moves
        .iter()
        .map(|m| m.action.map_or(-1, |a| a as i64))
        .collect();
    Ok(actions.into_pyarray(py))
}

pub fn next_hops(
    py: Python<'_>,
    world: &CoreWorld,
    queries: Vec<TeacherQuery>,
) -> PyResult<Vec<String>> {
    let moves = py
        .detach(|| navigation::teacher_moves(world, &queries))
        .map_err(to_py)?;
    // Both lookups succeeded inside teacher_moves, so the scans exist.
    queries
        .iter()
        .zip(moves)
        .map(|(q, m)| world.scan(&q.scan).map(|g| g.viewpoints()[m.next].clone()))
        .collect::<Result<_, _>>()
        .map_err(to_py)
}
