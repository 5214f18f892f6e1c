//! Thin pyo3 layer over `altr-core`: converts types, releases the GIL, maps errors.

mod errors;
mod world;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<world::World>()?;
    m.add_function(wrap_pyfunction!(world::load_world, m)?)?;
    Ok(())
}
