//! Batched per-step distance rewards (paper Eq. 14) as one padded array.

use crate::errors::to_py;
use crate::world::World;
use altr_core::rewards::{batch_step_rewards, RewardQuery};
use numpy::{PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Per-step rewards of a batch of trajectories (paper Eq. 14): for states s_0..s_T and goal g,
/// r_t = d(s_t, g) - d(s_{t+1}, g) for t < T and r_T = 1 if d(s_T, g) < success_distance
/// else 0, with geodesic distances. Returns a float64 array (batch, longest trajectory); row b
/// holds len(trajectories[b]) rewards followed by zeros. Every trajectory must be a non-empty
/// walk (repeats allowed); a jump raises ValueError naming the scan and viewpoints.
#[pyfunction]
#[pyo3(signature = (world, scans, trajectories, goals, *, success_distance=3.0))]
pub fn step_rewards<'py>(
    py: Python<'py>,
    world: &World,
    scans: Vec<String>,
    trajectories: Vec<Vec<String>>,
    goals: Vec<String>,
    success_distance: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if scans.len() != trajectories.len() || scans.len() != goals.len() {
        return Err(PyValueError::new_err(format!(
            "scans, trajectories and goals must have the same length, got {}, {} and {}",
            scans.len(),
            trajectories.len(),
            goals.len()
        )));
    }
    let queries: Vec<RewardQuery> = scans
        .into_iter()
        .zip(trajectories)
        .zip(goals)
        .map(|((scan, trajectory), goal)| RewardQuery {
            scan,
            trajectory,
            goal,
        })
        .collect();
    let inner = world.inner.clone();
    let (flat, rows, cols) = py
        .detach(|| {
            let rewards = batch_step_rewards(&inner, &queries, success_distance)?;
            let cols = rewards.iter().map(Vec::len).max().unwrap_or(0);
            let mut flat = vec![0.0; rewards.len() * cols];
            for (row, r) in flat.chunks_mut(cols.max(1)).zip(&rewards) {
                row[..r.len()].copy_from_slice(r);
            }
            Ok::<_, altr_core::CoreError>((flat, rewards.len(), cols))
        })
        .map_err(to_py)?;
    numpy::PyArray1::from_vec(py, flat).reshape([rows, cols])
}
