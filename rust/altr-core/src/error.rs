//! The one error type of the core. Every variant names its culprit (file, scan, viewpoint),
//! so that the Python layer can raise a precise exception instead of crashing.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// A file or directory could not be read.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A connectivity file is not the Matterport3D format.
    #[error("{path}: malformed connectivity JSON: {message}")]
    Malformed { path: PathBuf, message: String },
    /// A scan id that the world does not hold.
    #[error("unknown scan '{0}'")]
    UnknownScan(String),
    /// A viewpoint id that is not an included viewpoint of the scan.
    #[error("unknown viewpoint '{viewpoint}' in scan '{scan}'")]
    UnknownViewpoint { scan: String, viewpoint: String },
    /// A move between two viewpoints that are not joined by an edge.
    #[error("scan '{scan}': '{from}' -> '{to}' is not an edge of the navigation graph")]
    NotAnEdge {
        scan: String,
        from: String,
        to: String,
    },
    /// A goal that no walk from the start reaches (another component of the graph).
    #[error("scan '{scan}': '{to}' is not reachable from '{from}'")]
    NoPath {
        scan: String,
        from: String,
        to: String,
    },
    /// Any other invalid argument (empty path, wrong array shape, bad parameter).
    #[error("{0}")]
    InvalidInput(String),
    /// An error inside one item of a batch (an episode, a trajectory), labelled so the caller
    /// knows which one; the Python exception type is the one of `source`.
    #[error("{label}: {source}")]
    InItem {
        label: String,
        #[source]
        source: Box<CoreError>,
    },
}

impl CoreError {
    /// Wraps an error with the label of the batch item it happened in.
    pub fn in_item(self, label: impl Into<String>) -> CoreError {
        CoreError::InItem {
            label: label.into(),
            source: Box::new(self),
        }
    }

    /// The innermost error (the one that decides the kind of failure).
    pub fn root(&self) -> &CoreError {
        match self {
            CoreError::InItem { source, .. } => source.root(),
            other => other,
        }
    }
}

/// Collects per-item results of a batch (computed in parallel, in item order) so that the
/// first failing item in order decides the error, whatever the thread count.
pub fn first_error<T>(results: Vec<Result<T>>) -> Result<Vec<T>> {
    results.into_iter().collect()
}

pub type Result<T> = std::result::Result<T, CoreError>;
