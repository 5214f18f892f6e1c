//! Maps `CoreError` variants to precise Python exceptions.

use altr_core::CoreError;
use pyo3::exceptions::{PyFileNotFoundError, PyKeyError, PyOSError, PyValueError};
use pyo3::PyErr;

pub fn to_py(err: CoreError) -> PyErr {
    let message = err.to_string();
    match err {
        CoreError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        CoreError::Io { .. } => PyOSError::new_err(message),
        CoreError::UnknownScan(_) | CoreError::UnknownViewpoint { .. } => {
            PyKeyError::new_err(message)
        }
        CoreError::Malformed { .. } | CoreError::NotAnEdge { .. } | CoreError::InvalidInput(_) => {
            PyValueError::new_err(message)
        }
    }
}
