//! Output and restart through `sph-h5part`, in the columns of its [`sph_h5part::schema`]
//! ([`fields`] maps the state onto them), and the 2D → 3D extrusion of a state ([`extrude`]).

pub mod extrude;
pub mod fields;
pub mod output;
pub mod restart;

use std::path::PathBuf;

/// Reading or writing an output series failed.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error(transparent)]
    H5Part(#[from] sph_h5part::Error),
    #[error("{path}: {problem}")]
    Restart { path: PathBuf, problem: String },
    #[error("cannot create output directory {path}: {source}")]
    Directory {
        path: PathBuf,
        source: std::io::Error,
    },
}
