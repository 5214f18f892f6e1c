//! Maps `CoreError` variants to precise Python exceptions.

use altr_core::CoreError;
use pyo3::exceptions::{PyFileNotFoundError, PyKeyError, PyOSError, PyValueError};
use pyo3::PyErr;

/// The exception of the innermost error, with the full (labelled) message: a batch error keeps
/// the type of what went wrong (KeyError for an unknown id) and names the item it happened in.
pub fn to_py(err: CoreError) -> PyErr {
    let message = err.to_string();
    match err.root() {
        CoreError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        CoreError::Io { .. } => PyOSError::new_err(message),
        CoreError::UnknownScan(_) | CoreError::UnknownViewpoint { .. } => {
            PyKeyError::new_err(message)
        }
        CoreError::Malformed { .. }
        | CoreError::NotAnEdge { .. }
        | CoreError::InvalidInput(_)
        | CoreError::InItem { .. } => PyValueError::new_err(message),
    }
}
