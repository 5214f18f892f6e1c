//! Thin pyo3 layer over `altr-core`: converts types, releases the GIL, maps errors.

mod bench;
mod candidates;
mod errors;
mod metrics;
mod mining;
mod navigation;
mod rewards;
mod world;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<world::World>()?;
    m.add_function(wrap_pyfunction!(world::load_world, m)?)?;
    m.add_class::<navigation::Navigable>()?;
    m.add_class::<candidates::Candidates>()?;
    m.add_function(wrap_pyfunction!(metrics::episode_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(rewards::step_rewards, m)?)?;
    m.add_function(wrap_pyfunction!(mining::mine_negatives, m)?)?;
    m.add_function(wrap_pyfunction!(mining::mine_negatives_arrays, m)?)?;
    m.add_class::<mining::MinedNegativeArrays>()?;
    // setattr, not add_function: the helper stays out of `__all__` (it is not public API)
    let checksum = wrap_pyfunction!(bench::all_pairs_checksum, m)?;
    m.setattr("_bench_all_pairs_checksum", checksum)?;
    Ok(())
}
