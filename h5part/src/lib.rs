//! `sph-h5part`: the H5Part particle file format, shared by every crate of the suite.
//!
//! Owns the on-disk layout of DESIGN.md §2 — one group `Step#N` per output step holding 1-D
//! datasets of equal length, one per particle attribute, with `TimeValue` and `Step` step
//! attributes and case metadata as file attributes — and the streaming access that lets a
//! desktop post-process steps larger than its memory. It does not know what the attributes
//! mean: particle physics, phases and units belong to the solver and the post-processors.
//!
//! Entry points:
//! - [`Writer::create`] (a whole file, renamed into place when complete) and
//!   [`Writer::open_series`] (a run's output, valid after every committed step), each step
//!   written through [`StepWriter`];
//! - [`Reader::open`] and [`StepReader`]: whole columns, ranges, chunk streams
//!   ([`StepReader::for_each_chunk`]) and selections ([`StepReader::read_masked`],
//!   [`StepReader::read_indices`]) that never hold the whole column;
//! - [`merge`]: per-rank pieces into one file, streaming (the paper's "domain reconstruction");
//! - [`inspect`]: the summary the `h5part inspect` command prints.
//!
//! Every failure is an [`Error`] that names the file (and step and dataset where there is one).

mod error;
mod inspect;
mod merge;
mod read;
mod types;
mod write;

pub use error::{Error, Result};
pub use inspect::{inspect, Inspection, StepSummary};
pub use merge::merge;
pub use read::{DatasetInfo, Reader, StepReader, DEFAULT_READ_CHUNK};
pub use types::{AttrValue, DType, Element};
pub use write::{DatasetWriter, StepWriter, Writer, WriterOptions};

/// Step groups are `Step#<N>`, N a decimal number (the H5Part convention).
pub(crate) const STEP_PREFIX: &str = "Step#";

/// Steps being written live under this prefix until complete; readers never see them.
pub(crate) const PARTIAL_PREFIX: &str = ".partial-";

pub(crate) fn step_group_name(index: u64) -> String {
    format!("{STEP_PREFIX}{index}")
}
