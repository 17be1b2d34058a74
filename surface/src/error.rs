//! The crate's error type: one variant per kind of bad input, each naming what is wrong.

use std::path::PathBuf;

/// Errors of every library entry point.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("point {index} has a non-finite coordinate (NaN or infinity)")]
    NonFinite { index: usize },
    #[error("need at least 4 distinct points for a 3D triangulation, got {count}")]
    TooFewPoints { count: usize },
    #[error("{count} points exceed the 32-bit index range of the triangulation")]
    TooManyPoints { count: usize },
    #[error("alpha must be a positive finite number (in units of dx), got {0}")]
    BadAlpha(f64),
    #[error("dx must be a positive finite number, got {0}")]
    BadDx(f64),
    #[error("{what} must be a positive finite number, got {value}")]
    BadParameter { what: &'static str, value: f64 },
    #[error("no particles to build a surface from ({0})")]
    Empty(String),
    #[error(transparent)]
    H5Part(#[from] sph_h5part::Error),
    #[error("{}: {message}", path.display())]
    Input { path: PathBuf, message: String },
    // The I/O error is part of the message, not a source, so chains print it once.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
