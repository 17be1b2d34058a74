//! Errors of building a recording.

use std::path::PathBuf;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input series could not be read.
    #[error(transparent)]
    Input(#[from] sph_h5part::Error),
    /// The parameters do not fit the input (no such steps, bad slab axis…).
    #[error("{path}: {message}")]
    Params { path: PathBuf, message: String },
    /// A surface or droplet overlay failed for a step.
    #[error("{path}: Step#{step}: {what}: {message}")]
    Overlay {
        path: PathBuf,
        step: u64,
        what: &'static str,
        message: String,
    },
    /// The rerun recording stream failed.
    #[error("{path}: recording: {message}")]
    Recording { path: PathBuf, message: String },
    /// Moving the finished recording into place failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
