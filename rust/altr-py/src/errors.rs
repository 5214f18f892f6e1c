//! Maps `CoreError` variants to precise Python exceptions. The four that callers will want to
//! catch get a named type (as rustworkx does), each a subclass of the built-in raised before
//! they existed, so that `except KeyError` / `except ValueError` clauses keep working.

use altr_core::CoreError;
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    altr_core,
    UnknownScanError,
    PyKeyError,
    "A scan id that the World does not hold."
);
create_exception!(
    altr_core,
    UnknownViewpointError,
    PyKeyError,
    "A viewpoint id that is not an included viewpoint of the scan."
);
create_exception!(
    altr_core,
    NotAnEdgeError,
    PyValueError,
    "A move between two viewpoints that no edge of the navigation graph joins."
);
create_exception!(
    altr_core,
    NoPathError,
    PyValueError,
    "A goal that no walk from the start reaches (another component of the graph)."
);

/// Adds the exception types to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("UnknownScanError", py.get_type::<UnknownScanError>())?;
    m.add(
        "UnknownViewpointError",
        py.get_type::<UnknownViewpointError>(),
    )?;
    m.add("NotAnEdgeError", py.get_type::<NotAnEdgeError>())?;
    m.add("NoPathError", py.get_type::<NoPathError>())?;
    Ok(())
}

/// The exception of the innermost error, with the full (labelled) message: a batch error keeps
/// the type of what went wrong (UnknownViewpointError for an unknown id) and names the item it
/// happened in.
pub fn to_py(err: CoreError) -> PyErr {
    let message = err.to_string();
    match err.root() {
        CoreError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        CoreError::Io { .. } => PyOSError::new_err(message),
        CoreError::UnknownScan(_) => UnknownScanError::new_err(message),
        CoreError::UnknownViewpoint { .. } => UnknownViewpointError::new_err(message),
        CoreError::NotAnEdge { .. } => NotAnEdgeError::new_err(message),
        CoreError::NoPath { .. } => NoPathError::new_err(message),
        CoreError::Malformed { .. } | CoreError::InvalidInput(_) | CoreError::InItem { .. } => {
            PyValueError::new_err(message)
        }
    }
}
