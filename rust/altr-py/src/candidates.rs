//! Batched candidates of B agents as padded numpy arrays (`World.candidates`).

use crate::errors::to_py;
use altr_core::candidates::{batch_candidates, CandidateQuery};
use altr_core::World as CoreWorld;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The navigable directions of a batch of agents as (batch, width) arrays, `width` being the
/// most neighbours any agent has; row b lists agent b's neighbours in the order of
/// `World.navigable` and padding has `mask` False, `index` and `view_index` -1, zeros elsewhere.
/// `index`: neighbour index in `World.viewpoints(scan)` (int64); `heading`: the neighbour's
/// heading minus the agent's heading, wrapped to (-pi, pi] (float64 radians, positive =
/// clockwise = to the right); `absolute_heading`: the neighbour's heading in [0, 2 pi);
/// `elevation`, `distance` (metres), `view_index` (0-35, int64), `mask` (bool).
#[pyclass(module = "altr_core", frozen, get_all)]
pub struct Candidates {
    pub index: Py<PyArray2<i64>>,
    pub heading: Py<PyArray2<f64>>,
    pub absolute_heading: Py<PyArray2<f64>>,
    pub elevation: Py<PyArray2<f64>>,
    pub distance: Py<PyArray2<f64>>,
    pub view_index: Py<PyArray2<i64>>,
    pub mask: Py<PyArray2<bool>>,
}

#[pymethods]
impl Candidates {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.mask.bind(py).shape()[0]
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let shape = self.mask.bind(py).shape().to_vec();
        format!("Candidates(batch={}, width={})", shape[0], shape[1])
    }
}

fn grid<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    batch: usize,
    width: usize,
) -> PyResult<Py<PyArray2<T>>> {
    Ok(PyArray1::from_vec(py, values)
        .reshape([batch, width])?
        .unbind())
}

pub fn candidates(
    py: Python<'_>,
    world: &CoreWorld,
    scans: Vec<String>,
    viewpoints: Vec<String>,
    headings: Vec<f64>,
) -> PyResult<Candidates> {
    if scans.len() != viewpoints.len() || scans.len() != headings.len() {
        return Err(PyValueError::new_err(format!(
            "scans, viewpoints and headings must have the same length, got {}, {} and {}",
            scans.len(),
            viewpoints.len(),
            headings.len()
        )));
    }
    let queries: Vec<CandidateQuery> = scans
        .into_iter()
        .zip(viewpoints)
        .zip(headings)
        .map(|((scan, viewpoint), heading)| CandidateQuery {
            scan,
            viewpoint,
            heading,
        })
        .collect();
    let c = py
        .detach(|| batch_candidates(world, &queries))
        .map_err(to_py)?;
    let (b, w) = (c.batch, c.width);
    Ok(Candidates {
        index: grid(py, c.index, b, w)?,
        heading: grid(py, c.heading, b, w)?,
        absolute_heading: grid(py, c.absolute_heading, b, w)?,
        elevation: grid(py, c.elevation, b, w)?,
        distance: grid(py, c.distance, b, w)?,
        view_index: grid(py, c.view_index, b, w)?,
        mask: grid(py, c.mask, b, w)?,
    })
}
