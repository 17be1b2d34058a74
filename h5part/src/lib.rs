//! `sph-h5part`: the H5Part particle files of the suite, shared by every crate.
//!
//! Owns the on-disk layout — one group `Step#N` per output step holding 1-D datasets of equal
//! length, one per particle attribute, with `TimeValue` and `Step` step attributes and case
//! metadata as file attributes — the particle schema those datasets follow ([`schema`]: column
//! names, element types, units, phase numbers), and the streaming access that lets a desktop
//! post-process steps larger than its memory. It does not own the physics behind the columns
//! (the solver) nor what post-processing makes of them.
//!
//! Entry points:
//! - [`Writer::create`] (a whole file, renamed into place when complete) and
//!   [`Writer::open_series`] (a run's output: an index of external links to one file per
//!   step, valid after every committed step and after a crash at any point), each step
//!   written through [`StepWriter`]; [`remove_series`] and [`steps_dir`] for the files of a
//!   series;
//! - [`Reader::open`] and [`StepReader`]: whole columns, ranges, chunk streams
//!   ([`StepReader::for_each_chunk`]) and selections ([`StepReader::read_masked`],
//!   [`StepReader::read_indices`]) that never hold the whole column;
//! - [`StepReader::phase_mask`] and [`StepReader::read_particles`]: these columns of these
//!   phases of a step, as a [`ParticleSet`] ([`particles`]);
//! - [`Precision`]: the stored type of the floating-point columns (`f64`, or `f32` at about
//!   half the bytes per particle), chosen by [`WriterOptions::precision`]; readers take either;
//! - [`StepSelection`]: the `--steps` syntax of every command ([`steps`]);
//! - [`merge`]: per-rank pieces into one file, streaming (the paper's "domain reconstruction"),
//!   at most [`DEFAULT_MAX_OPEN`] (or a chosen number of) pieces open at a time;
//! - [`split`]: one step into pieces by each row's owner, streaming, a bounded number of
//!   pieces open at a time (what `sph-solve decompose` writes);
//! - [`extract`]: the particles of chosen phases, a box and a stride, with chosen columns, of
//!   chosen steps, into a new series, streaming in memory independent of the step's size;
//! - [`inspect`]: the summary the `h5part inspect` command prints.
//!
//! Every failure is an [`Error`] that names the file (and step and dataset where there is one).

pub mod cli;
mod copy;
mod error;
mod extract;
mod inspect;
mod merge;
pub mod particles;
mod precision;
mod read;
pub mod schema;
mod split;
pub mod steps;
mod types;
mod write;

pub use error::{Error, Result};
pub use extract::{extract, ExtractedStep, Filter, Region, EXTRACT_ATTR, REGION_SYNTAX};
pub use inspect::{inspect, Inspection, StepSummary};
pub use merge::{merge, merge_bounded, DEFAULT_MAX_OPEN};
pub use particles::{Columns, ParticleSet, Phase, PhaseMask};
pub use precision::{Precision, PrecisionError};
pub use read::{DatasetInfo, Reader, StepReader, DEFAULT_READ_CHUNK};
pub use split::{split, Owners};
pub use steps::{StepSelection, StepSelectionError, STEP_SELECTION_HELP, STEP_SELECTION_SYNTAX};
pub use types::{AttrValue, DType, Element};
pub use write::{
    remove_series, steps_dir, DatasetWriter, RealDatasetWriter, StepWriter, Writer, WriterOptions,
};

/// Step groups are `Step#<N>`, N a decimal number (the H5Part convention).
pub(crate) const STEP_PREFIX: &str = "Step#";

/// How a file is opened by [`open_file`].
#[derive(Clone, Copy)]
pub(crate) enum Access {
    Read,
    /// A new file (an existing one is truncated).
    Create,
}

/// Open or create the file at `path`. The name goes to the HDF5 library as the bytes it is:
/// the `hdf5` crate takes only UTF-8 names, and a Unix path is any bytes (a directory named in
/// another encoding). HDF5's advisory file locks live on file descriptors that HDF5 opens
/// without close-on-exec, so a child process started while a file is open (a test, a pipeline
/// stage, `mpirun`) inherits the lock and keeps the file locked after we close it. Locking is
/// off: writers publish whole files by rename and series steps by linking them whole, so a
/// reader never sees a half-written file or step, locks or not.
pub(crate) fn open_file(path: &std::path::Path, access: Access) -> hdf5::Result<hdf5::File> {
    use hdf5_sys::h5f::{H5Fcreate, H5Fopen, H5F_ACC_RDONLY, H5F_ACC_TRUNC};
    use std::os::unix::ffi::OsStrExt;
    let name = std::ffi::CString::new(path.as_os_str().as_bytes())
        .map_err(|_| hdf5::Error::from("a file name with a NUL byte"))?;
    let fapl = hdf5::plist::FileAccessBuilder::new()
        .file_locking(false)
        .finish()?;
    hdf5::sync::sync(|| {
        // SAFETY: `name` is a NUL-terminated string that outlives the call, `fapl` an open
        // property list; the identifier returned is owned by the `File` made from it.
        let id = unsafe {
            match access {
                Access::Read => H5Fopen(name.as_ptr(), H5F_ACC_RDONLY, fapl.id()),
                Access::Create => H5Fcreate(
                    name.as_ptr(),
                    H5F_ACC_TRUNC,
                    hdf5_sys::h5p::H5P_DEFAULT,
                    fapl.id(),
                ),
            }
        };
        let id = hdf5::h5check(id)?;
        // SAFETY: a new file identifier, owned by nothing else.
        unsafe { hdf5::from_id::<hdf5::File>(id) }
    })
}

/// Why `path` could not be opened: a file that does not carry the HDF5 signature is "not an
/// HDF5 file"; one that does failed for another reason, which the HDF5 error tells.
pub(crate) fn open_error(path: &std::path::Path, error: hdf5::Error) -> Error {
    const SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";
    let mut head = [0u8; 8];
    let is_hdf5 = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok()
        && &head == SIGNATURE;
    if is_hdf5 {
        Error::Open {
            path: path.to_path_buf(),
            reason: crate::error::hdf5_reason(&error),
        }
    } else {
        Error::NotHdf5 {
            path: path.to_path_buf(),
        }
    }
}

pub(crate) fn step_group_name(index: u64) -> String {
    format!("{STEP_PREFIX}{index}")
}
